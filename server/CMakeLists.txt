# paxsense_server: HTTP front end, router, API handlers, store, auth, metrics.
include(${PAXSENSE_ROOT}/cmake/embed.cmake)
file(GLOB PAXSENSE_MIGRATION_FILES CONFIGURE_DEPENDS ${PAXSENSE_ROOT}/migrations/*.sql)
list(SORT PAXSENSE_MIGRATION_FILES)
paxsense_embed(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/embedded_migrations.cpp
               NAMESPACE paxsense::embedded FUNCTION migration_files FILES ${PAXSENSE_MIGRATION_FILES})

add_library(paxsense_server STATIC
  http/message.cpp
  http/router.cpp
  http/http_server.cpp
  store/migrations.cpp
  store/store.cpp
  auth/auth.cpp
  api/api.cpp
  api/views.cpp
  api/cars.cpp
  api/trains.cpp
  api/summaries.cpp
  api/fleet.cpp
  api/ops.cpp
  api/static_files.cpp
  api/feed.cpp
  feed/outbox.cpp
  feed/selection.cpp
  feed/messages.cpp
  feed/feed_hub.cpp
  metrics.cpp
  estimation.cpp
  rate_limiter.cpp
  server_app.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/embedded_migrations.cpp
)
target_link_libraries(paxsense_server PUBLIC paxsense_common paxsense_net PRIVATE SQLite::SQLite3)

add_executable(paxsense-server main.cpp)
target_link_libraries(paxsense-server PRIVATE paxsense_server)
