// Consumer program of the CMake package tests: whether lithodem's force loop is compiled
// parallel in this translation unit (LITHODEM_HAS_OPENMP, core/config.hpp) and whether the
// OpenMP runtime it links gives a team of more than one thread. Built against lithodem::openmp
// (EXPECT_OPENMP=1) and against lithodem::lithodem (EXPECT_OPENMP=0). Exit code 0 when both
// match the expectation.
#include <lithodem/core/config.hpp>

#include <cstdio>
#if defined(_OPENMP)
#include <omp.h>
#endif

int main() {
  int team = 1;
#if defined(_OPENMP)
  // Two threads asked for explicitly: the check must not depend on the machine's core count
  // or OMP_NUM_THREADS.
#pragma omp parallel num_threads(2)
  {
#pragma omp single
    team = omp_get_num_threads();
  }
#endif
  std::printf("LITHODEM_HAS_OPENMP=%d, team of %d (expected %s)\n", LITHODEM_HAS_OPENMP, team,
              EXPECT_OPENMP ? "OpenMP with a team of 2" : "serial");
  const bool ok = EXPECT_OPENMP ? (LITHODEM_HAS_OPENMP == 1 && team == 2)
                                : (LITHODEM_HAS_OPENMP == 0 && team == 1);
  return ok ? 0 : 1;
}
