// Scaffolding; replaced as the benchmark lands.
#include <benchmark/benchmark.h>
BENCHMARK_MAIN();
