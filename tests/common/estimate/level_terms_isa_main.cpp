// main() of the kernel tests built for one x86-64 ISA level (tests/CMakeLists.txt): runs them
// when this processor has that level, and otherwise exits 77, which CTest reports as skipped
// (the kernels would stop on an illegal instruction).
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>
#include <cstdio>
#include <cstring>

#ifndef PAXSENSE_KERNEL_ISA
#error "PAXSENSE_KERNEL_ISA: the ISA level the kernels were built for (x86-64, x86-64-v3, x86-64-v4)"
#endif

namespace {
bool processor_has(const char* isa) {
  __builtin_cpu_init();
  if (std::strcmp(isa, "x86-64-v4") == 0) return __builtin_cpu_supports("x86-64-v4");
  if (std::strcmp(isa, "x86-64-v3") == 0) return __builtin_cpu_supports("x86-64-v3");
  return true;  // x86-64: every x86-64 processor
}
}  // namespace

int main(int argc, char** argv) {
  if (!processor_has(PAXSENSE_KERNEL_ISA)) {
    std::printf("this processor lacks %s: the kernels built for it are not tested here\n", PAXSENSE_KERNEL_ISA);
    return 77;
  }
  std::printf("likelihood kernels built for %s\n", PAXSENSE_KERNEL_ISA);
  return Catch::Session().run(argc, argv);
}
