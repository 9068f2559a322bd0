// SPDX-License-Identifier: Apache-2.0
// The parts of the `_rarm` extension module, each adding its classes to the module.
#pragma once

#include <pybind11/pybind11.h>

#include <memory>

#include "rarm/model.h"

namespace rarm::python {

/// `model`, or Model::default() (loaded without the GIL) when it is None.
std::shared_ptr<const Model> model_or_default(const std::shared_ptr<Model>& model);

void bind_model(pybind11::module_& module);      // Model, ModelConfig, TensorDescription
void bind_reference(pybind11::module_& module);  // Reference, read_frames
void bind_session(pybind11::module_& module);    // RewardSession, MultiCameraSession, Step
void bind_gate(pybind11::module_& module);       // calibrate_gate, GateCalibration, ProgressGate, tracking_window

}  // namespace rarm::python
