# SPDX-License-Identifier: Apache-2.0
add_library(rarm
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
  model/pooling.cpp
  model/clip_encoder.cpp
  model/comparator.cpp
  model/model.cpp
  model/synthetic_checkpoint.cpp
  io/video.cpp
  session/progress_gate.cpp
  session/reference.cpp
  session/session.cpp
)
add_library(rarm::rarm ALIAS rarm)
rarm_set_warnings(rarm)
target_include_directories(rarm
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# Eigen must not start threads of its own: rarm's ThreadPool owns all parallelism.
target_compile_definitions(rarm PRIVATE EIGEN_DONT_PARALLELIZE)
target_link_libraries(rarm
  PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json ${OpenCV_LIBS}
  PUBLIC Threads::Threads)

# The default model (models/README.md): installed with rarm, and found in the source tree by programs run
# from a build tree.
set(RARM_DEFAULT_MODEL_SOURCE ${PROJECT_SOURCE_DIR}/models/rarm-tiny.safetensors)
set(RARM_DEFAULT_MODEL_INSTALLED ${CMAKE_INSTALL_FULL_DATADIR}/rarm/models/default.safetensors)
set_source_files_properties(model/model.cpp PROPERTIES COMPILE_DEFINITIONS
  "RARM_INSTALLED_MODEL=\"${RARM_DEFAULT_MODEL_INSTALLED}\";RARM_SOURCE_MODEL=\"${RARM_DEFAULT_MODEL_SOURCE}\"")
install(FILES ${RARM_DEFAULT_MODEL_SOURCE} DESTINATION ${CMAKE_INSTALL_DATADIR}/rarm/models
        RENAME default.safetensors)
