# Bundles the web pages for serving: web/*.html|js|css|svg plus the chart library from
# web/node_modules (installed by `npm ci` in scripts/build.sh) into OUT (build/web). Nothing is
# loaded from a CDN at run time.
#   cmake -DSRC=web -DOUT=build/web -P bundle_web.cmake
file(GLOB pages ${SRC}/*.html ${SRC}/*.js ${SRC}/*.css ${SRC}/*.svg)
set(uplot ${SRC}/node_modules/uplot/dist)
if(NOT EXISTS ${uplot}/uPlot.iife.min.js)
  message(FATAL_ERROR "web: ${uplot}/uPlot.iife.min.js is missing; run `npm ci --prefix web` (scripts/build.sh does)")
endif()
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT}/vendor)
file(COPY ${pages} DESTINATION ${OUT})
file(COPY ${uplot}/uPlot.iife.min.js ${uplot}/uPlot.min.css ${SRC}/node_modules/uplot/LICENSE DESTINATION ${OUT}/vendor)
