# SPDX-License-Identifier: Apache-2.0
# The kernels, compiled once per instruction set (src/kernels/kernel_set.h); dispatch.cpp picks one at
# run time. Every x86-64 build carries all three sets, whatever CPU it is built on.
set(RARM_KERNEL_SETS generic)
set(RARM_KERNEL_FLAGS_generic "")
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  list(APPEND RARM_KERNEL_SETS avx2 avx512 avx512bf16)
  set(RARM_KERNEL_FLAGS_avx2 -mavx2 -mfma -mf16c)
  set(RARM_KERNEL_FLAGS_avx512 -mavx512f -mavx512bw -mavx512dq -mavx512vl -mavx2 -mfma -mf16c)
  # The AVX-512 set plus the bf16 dot product (Zen 4 and later, Cooper Lake, Sapphire Rapids).
  set(RARM_KERNEL_FLAGS_avx512bf16 ${RARM_KERNEL_FLAGS_avx512} -mavx512bf16)
endif()
set(RARM_KERNEL_OBJECTS)
foreach(set ${RARM_KERNEL_SETS})
  add_library(rarm_kernels_${set} OBJECT kernels/isa_kernels.cpp)
  rarm_set_warnings(rarm_kernels_${set})
  target_include_directories(rarm_kernels_${set} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(rarm_kernels_${set} PRIVATE RARM_ISA_NS=${set} RARM_EIGEN_NS=Eigen_${set}
                             EIGEN_DONT_PARALLELIZE)
  target_compile_options(rarm_kernels_${set} PRIVATE ${RARM_KERNEL_FLAGS_${set}})
  if(set MATCHES "^avx512" AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # GCC 12 reports its own avx512fintrin.h masks as maybe-uninitialized when Eigen's packets inline.
    target_compile_options(rarm_kernels_${set} PRIVATE -Wno-maybe-uninitialized)
  endif()
  target_link_libraries(rarm_kernels_${set} PRIVATE Eigen3::Eigen)
  list(APPEND RARM_KERNEL_OBJECTS $<TARGET_OBJECTS:rarm_kernels_${set}>)
endforeach()
set(RARM_KERNEL_SETS ${RARM_KERNEL_SETS} PARENT_SCOPE)

add_library(rarm
  ${RARM_KERNEL_OBJECTS}
  kernels/dispatch.cpp
  error.cpp
  util/check.cpp
  util/thread_pool.cpp
  io/mapped_file.cpp
  io/safetensors.cpp
  model/config.cpp
  model/tensor_table.cpp
  model/weights.cpp
  model/preprocess.cpp
  model/rope.cpp
  model/layers.cpp
  model/vit_encoder.cpp
  model/frame_encoder.cpp
  model/pooling.cpp
  model/clip_encoder.cpp
  model/comparator.cpp
  model/model.cpp
  io/video.cpp
  session/progress_gate.cpp
  session/frame_transform.cpp
  experimental/colour_match.cpp
  session/reference.cpp
  session/session.cpp
  session/multi_camera.cpp
  experimental/view_align.cpp
  experimental/focus.cpp
  experimental/rebase.cpp
  experimental/overlay_repair.cpp
)
add_library(rarm::rarm ALIAS rarm)
rarm_set_warnings(rarm)
target_include_directories(rarm
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# Eigen must not start threads of its own: rarm's ThreadPool owns all parallelism.
target_compile_definitions(rarm PRIVATE EIGEN_DONT_PARALLELIZE)
if("avx512" IN_LIST RARM_KERNEL_SETS)
  target_compile_definitions(rarm PRIVATE RARM_HAVE_X86_SETS)
endif()
target_link_libraries(rarm
  PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json ${OpenCV_LIBS}
  PUBLIC Threads::Threads)

# Checkpoints of synthetic weights for the tests and benchmarks (bit-identical to tools/rarm_ref/synthetic.py);
# not part of the installed library.
add_library(rarm_synthetic STATIC model/synthetic_checkpoint.cpp)
rarm_set_warnings(rarm_synthetic)
target_include_directories(rarm_synthetic PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rarm_synthetic PUBLIC rarm PRIVATE Eigen3::Eigen)

# The default model (models/README.md): installed with rarm, and found in the source tree by programs run
# from a build tree.
set(RARM_DEFAULT_MODEL_SOURCE ${PROJECT_SOURCE_DIR}/models/rarm-tiny.safetensors)
set(RARM_DEFAULT_MODEL_INSTALLED ${CMAKE_INSTALL_FULL_DATADIR}/rarm/models/default.safetensors)
set_source_files_properties(model/model.cpp PROPERTIES COMPILE_DEFINITIONS
  "RARM_INSTALLED_MODEL=\"${RARM_DEFAULT_MODEL_INSTALLED}\";RARM_SOURCE_MODEL=\"${RARM_DEFAULT_MODEL_SOURCE}\"")
install(FILES ${RARM_DEFAULT_MODEL_SOURCE} DESTINATION ${CMAKE_INSTALL_DATADIR}/rarm/models
        RENAME default.safetensors)
