# SPDX-License-Identifier: Apache-2.0
# latency_vs_baselines: this runtime against PyTorch, ONNX Runtime and the paper's baselines (README.md).
add_executable(latency_vs_baselines latency_vs_baselines.cpp self_latency.cpp shapes.cpp)
rarm_set_warnings(latency_vs_baselines)
target_include_directories(latency_vs_baselines PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(latency_vs_baselines PRIVATE RARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(latency_vs_baselines PRIVATE rarm rarm_synthetic Eigen3::Eigen nlohmann_json::nlohmann_json)

# Per-kernel micro-benchmarks (Google Benchmark, Debian's libbenchmark-dev).
find_package(benchmark REQUIRED)
add_executable(kernel_bench kernel_bench.cpp)
rarm_set_warnings(kernel_bench)
target_include_directories(kernel_bench PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(kernel_bench PRIVATE rarm benchmark::benchmark)
