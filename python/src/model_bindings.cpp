// SPDX-License-Identifier: Apache-2.0
// rarm.Model, rarm.ModelConfig, rarm.TensorDescription.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <array>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "arrays.h"
#include "bindings.h"
#include "frames.h"
#include "rarm/error.h"
#include "rarm/model.h"
#include "rarm/thread_pool.h"

namespace py = pybind11;

namespace rarm::python {

namespace {

FileAccess parse_access(const std::string& name) {
  if (name == "auto") return FileAccess::kAuto;
  if (name == "map") return FileAccess::kMap;
  if (name == "read") return FileAccess::kRead;
  throw Error(ErrorCode::kArgument, "access must be \"auto\", \"map\" or \"read\", got \"" + name + "\"");
}

Precision parse_precision(const std::string& name) {
  if (name == "f32") return Precision::kF32;
  if (name == "bf16") return Precision::kBF16;
  throw Error(ErrorCode::kArgument, "precision must be \"f32\" or \"bf16\", got \"" + name + "\"");
}

// pybind11 holds no pointers to const; every Model method is const, so Python cannot change one.
std::shared_ptr<Model> load(const std::filesystem::path& path, const std::string& access,
                            const std::string& precision, bool check_finite) {
  LoadOptions options{parse_access(access), parse_precision(precision)};
  options.check_finite = check_finite;
  py::gil_scoped_release release;
  return std::const_pointer_cast<Model>(Model::load(path.string(), options));
}

py::tuple as_tuple(const std::array<float, 3>& values) {
  return py::make_tuple(values[0], values[1], values[2]);
}

void bind_config(py::module_& module) {
  py::class_<ModelConfig>(module, "ModelConfig",
                          "The model's sizes and constants, as stored in the checkpoint (read-only).")
      .def_readonly("format_version", &ModelConfig::format_version)
      .def_readonly("frame_encoder", &ModelConfig::frame_encoder, "the frame encoder's architecture")
      .def_readonly("image_size", &ModelConfig::image_size)
      .def_readonly("patch_size", &ModelConfig::patch_size)
      .def_property_readonly("image_mean", [](const ModelConfig& c) { return as_tuple(c.image_mean); }, "RGB")
      .def_property_readonly("image_std", [](const ModelConfig& c) { return as_tuple(c.image_std); }, "RGB")
      .def_readonly("encoder_dim", &ModelConfig::encoder_dim)
      .def_readonly("encoder_layers", &ModelConfig::encoder_layers)
      .def_readonly("encoder_heads", &ModelConfig::encoder_heads)
      .def_readonly("encoder_registers", &ModelConfig::encoder_registers)
      .def_readonly("encoder_mlp_dim", &ModelConfig::encoder_mlp_dim)
      .def_readonly("encoder_rope_base", &ModelConfig::encoder_rope_base)
      .def_readonly("encoder_rope_bf16_periods", &ModelConfig::encoder_rope_bf16_periods)
      .def_readonly("layer_norm_eps", &ModelConfig::layer_norm_eps)
      .def_readonly("lora_rank", &ModelConfig::lora_rank)
      .def_readonly("lora_alpha", &ModelConfig::lora_alpha)
      .def_readonly("pool_grid", &ModelConfig::pool_grid)
      .def_readonly("clip_length", &ModelConfig::clip_length)
      .def_readonly("frame_stride", &ModelConfig::frame_stride)
      .def_readonly("temporal_dim", &ModelConfig::temporal_dim)
      .def_readonly("temporal_heads", &ModelConfig::temporal_heads)
      .def_readonly("temporal_mlp_dim", &ModelConfig::temporal_mlp_dim)
      .def_readonly("temporal_rope_base", &ModelConfig::temporal_rope_base)
      .def_readonly("comparator_heads", &ModelConfig::comparator_heads)
      .def_readonly("comparator_proj_dim", &ModelConfig::comparator_proj_dim)
      .def_readonly("gate_slack", &ModelConfig::gate_slack)
      .def_property_readonly("gate_slack_unit",
                             [](const ModelConfig& c) { return slack_unit_name(c.gate_slack_unit); })
      .def_property_readonly("grid", &ModelConfig::grid)
      .def_property_readonly("patch_count", &ModelConfig::patch_count)
      .def_property_readonly("prefix_tokens", &ModelConfig::prefix_tokens)
      .def_property_readonly("pooled_tokens", &ModelConfig::pooled_tokens)
      .def_property_readonly("clip_tokens", &ModelConfig::clip_tokens)
      .def("to_json", &ModelConfig::to_json, "The `rarm.config` JSON of this config.")
      .def(
          "to_dict",
          [](const ModelConfig& c) { return py::module_::import("json").attr("loads")(c.to_json()); },
          "Every stored field, by its `rarm.config` name.")
      .def("__repr__", [](const ModelConfig& c) { return "rarm.ModelConfig(" + c.to_json() + ")"; });
}

void bind_tensor_description(py::module_& module) {
  py::class_<TensorDescription>(module, "TensorDescription", "One tensor of the checkpoint, as stored.")
      .def_readonly("name", &TensorDescription::name)
      .def_readonly("dtype", &TensorDescription::dtype, "\"F32\", \"F16\" or \"BF16\"")
      .def_property_readonly("shape",
                             [](const TensorDescription& t) { return py::tuple(py::cast(t.shape)); })
      .def("__repr__", [](const TensorDescription& t) {
        return "rarm.TensorDescription(" + t.name + ", " + t.dtype + ", " +
               std::string(py::str(py::tuple(py::cast(t.shape)))) + ")";
      });
}

}  // namespace

void bind_model(py::module_& module) {
  bind_config(module);
  bind_tensor_description(module);
  py::class_<Model, std::shared_ptr<Model>>(
      module, "Model",
      "A loaded RARM checkpoint. Immutable; share one among any number of references, sessions and threads.")
      .def_static("load", &load, py::arg("path"), py::kw_only(), py::arg("access") = "auto",
                  py::arg("precision") = "f32", py::arg("check_finite") = true,
                  "Loads and checks a checkpoint. access: \"auto\" (memory-map, else read), \"map\" or "
                  "\"read\". precision: \"f32\", or \"bf16\" for bf16 linear layers (CPUs with AVX512-BF16; "
                  "about twice the GEMM speed, scores within about 1e-2). check_finite=False skips the check "
                  "that every weight is finite (for files you trust). Raises rarm.Error naming the file and "
                  "what is wrong.")
      .def_static(
          "default",
          [](const std::string& access, const std::string& precision) {
            return load(Model::default_path(), access, precision, /*check_finite=*/true);
          },
          py::kw_only(), py::arg("access") = "auto", py::arg("precision") = "f32",
          "Loads the default model: $RARM_MODEL, else the copy installed with rarm, else the source tree's.")
      .def_static("default_path", &Model::default_path, "Where `Model.default()` loads from.")
      .def_property_readonly("path", &Model::path)
      .def_property_readonly("config", &Model::config)
      .def_property_readonly(
          "precision", [](const Model& m) { return m.precision() == Precision::kBF16 ? "bf16" : "f32"; },
          "Arithmetic of the linear layers: \"f32\" or \"bf16\".")
      .def_property_readonly("parameter_count", &Model::parameter_count,
                             "Stored parameters, LoRA adapters included, the unused mask token excluded.")
      .def_property_readonly("tensors", &Model::tensors, "Every tensor of the checkpoint, in file order.")
      .def(
          "preprocess",
          [](const Model& model, const py::object& frame, bool bgr) {
            const BorrowedFrames frames = borrow_frame(frame, bgr);
            std::vector<float> pixels;
            {
              py::gil_scoped_release release;
              pixels = model.preprocess(frames.views.front());
            }
            const py::ssize_t size = model.config().image_size;
            return take_as_array(std::move(pixels), {3, size, size});
          },
          py::arg("frame"), py::kw_only(), py::arg("bgr") = false,
          "The frame as the encoder sees it: float32 (3, S, S), RGB, normalised.")
      .def(
          "encode_frame",
          [](const Model& model, const py::object& frame, bool bgr, int threads) {
            const BorrowedFrames frames = borrow_frame(frame, bgr);
            std::vector<float> tokens;
            {
              py::gil_scoped_release release;
              ThreadPool pool(threads);
              tokens = model.encode_frame(frames.views.front(), pool);
            }
            const ModelConfig& c = model.config();
            return take_as_array(std::move(tokens), {c.pooled_tokens(), c.encoder_dim});
          },
          py::arg("frame"), py::kw_only(), py::arg("bgr") = false, py::arg("threads") = 1,
          "Pooled frame tokens: float32 (G², D).")
      .def(
          "encode_frames",
          [](const Model& model, const py::object& frames, bool bgr, int threads) {
            const BorrowedFrames borrowed = borrow_frames(frames, bgr);
            std::vector<std::vector<float>> encoded;
            {
              py::gil_scoped_release release;
              ThreadPool pool(threads);
              encoded = model.encode_frames(borrowed.views, pool);
            }
            const ModelConfig& c = model.config();
            const size_t size = static_cast<size_t>(c.pooled_tokens()) * c.encoder_dim;
            std::vector<float> tokens;
            tokens.reserve(encoded.size() * size);
            for (const std::vector<float>& frame : encoded) tokens.insert(tokens.end(), frame.begin(), frame.end());
            return take_as_array(std::move(tokens), {static_cast<py::ssize_t>(encoded.size()), c.pooled_tokens(),
                                                     c.encoder_dim});
          },
          py::arg("frames"), py::kw_only(), py::arg("bgr") = false, py::arg("threads") = 1,
          "Pooled tokens of many frames ((N, H, W, 3) array or sequence of frames) encoded as one batch: "
          "float32 (N, G², D), each what encode_frame gives; RewardSession.push_encoded takes them row by row.")
      .def(
          "encode_clip",
          [](const Model& model, const std::vector<FloatArray>& pooled_frames, int threads) {
            std::vector<std::vector<float>> frames;
            for (const FloatArray& f : pooled_frames) frames.push_back(to_vector(f));
            std::vector<float> clip;
            {
              py::gil_scoped_release release;
              ThreadPool pool(threads);
              clip = model.encode_clip(frames, pool);
            }
            const ModelConfig& c = model.config();
            return take_as_array(std::move(clip), {c.clip_tokens(), c.temporal_dim});
          },
          py::arg("pooled_frames"), py::kw_only(), py::arg("threads") = 1,
          "T pooled frames (each from `encode_frame`, in time order) → clip representation, float32 "
          "(T·G², C).")
      .def(
          "compare",
          [](const Model& model, const FloatArray& x_clip, const FloatArray& y_clip, int threads) {
            const std::vector<float> x = to_vector(x_clip), y = to_vector(y_clip);
            py::gil_scoped_release release;
            ThreadPool pool(threads);
            return model.compare(x, y, pool);
          },
          py::arg("x_clip"), py::arg("y_clip"), py::kw_only(), py::arg("threads") = 1,
          "g(x, y): how well rollout clip x matches reference clip y (both from `encode_clip`).")
      .def("__repr__", [](const Model& model) {
        return "rarm.Model(" + model.path() + ", " + std::to_string(model.parameter_count()) + " parameters)";
      });
}

}  // namespace rarm::python
