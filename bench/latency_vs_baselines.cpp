// SPDX-License-Identifier: Apache-2.0
// latency_vs_baselines: this runtime against the same model in PyTorch (fp32, bf16) and ONNX Runtime,
// and against the paper's baseline reward models, on the same machine, weights and thread count, in one
// run. Each runtime is measured in a process of its own (so its peak RSS is its own); the peers are the
// scripts in bench/peers/. Prints markdown and writes markdown and JSON.
//
//   build/bench/latency_vs_baselines [--configs rarm-tiny,vits16,vitb16-384] [--refs 64,128,256]
//       [--threads 2] [--runs 7] [--peers torch,onnx,baselines] [--out bench/results/latency]
//       [--work DIR]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "kernels/kernel_set.h"
#include "model/synthetic_checkpoint.h"
#include "rarm/cpu.h"
#include "rarm/error.h"
#include "rarm/thread_pool.h"
#include "self_latency.h"
#include "shapes.h"
#include "util/check.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace rarm::bench {
namespace {

struct Options {
  std::vector<std::string> configs = {"rarm-tiny", "vits16", "vitb16-384"};
  std::vector<std::string> peers = {"torch", "onnx", "baselines"};
  LatencyPlan plan;
  std::string out = "bench/results/latency";
  std::string work = (fs::temp_directory_path() / "rarm-latency").string();
  std::string self_model;  // set: child mode, measure only this runtime on this checkpoint
  std::string self_json;
};

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, ',');) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

std::vector<int> split_ints(const std::string& s) {
  std::vector<int> out;
  for (const std::string& item : split(s)) out.push_back(std::stoi(item));
  return out;
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    RARM_CHECK(i + 1 < argc, ErrorCode::kArgument, flag, " needs a value");
    const std::string value = argv[++i];
    if (flag == "--configs") o.configs = split(value);
    else if (flag == "--peers") o.peers = value == "none" ? std::vector<std::string>{} : split(value);
    else if (flag == "--refs") o.plan.refs = split_ints(value);
    else if (flag == "--threads") o.plan.threads = std::stoi(value);
    else if (flag == "--runs") o.plan.runs = std::stoi(value);
    else if (flag == "--out") o.out = value;
    else if (flag == "--work") o.work = value;
    else if (flag == "--self") o.self_model = value;
    else if (flag == "--json") o.self_json = value;
    else if (flag == "--bf16") o.plan.bf16 = value == "1";
    else fail(ErrorCode::kArgument, "unknown option ", flag);
  }
  RARM_CHECK(o.plan.threads >= 1 && o.plan.runs >= 1, ErrorCode::kArgument, "--threads and --runs must be >= 1");
  return o;
}

std::string quote(const std::string& s) {
  std::string out = "'";
  for (char ch : s) out += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return out + "'";
}

std::string join(const std::vector<int>& v) {
  std::string out;
  for (int x : v) out += (out.empty() ? "" : ",") + std::to_string(x);
  return out;
}

std::string command_output(const std::string& command) {
  std::string out;
  if (FILE* pipe = popen(command.c_str(), "r")) {
    char buf[256];
    while (fgets(buf, sizeof buf, pipe)) out += buf;
    pclose(pipe);
  }
  while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
  return out;
}

std::string python() {
  const char* env = std::getenv("RARM_PYTHON");
  return env && *env ? env : "/usr/bin/python3";
}

// Runs one measurement command that writes `json_path`; returns its JSON, or an object with "error".
json run_measurement(const std::string& label, const std::string& command, const std::string& json_path) {
  std::fprintf(stderr, "[latency] %s\n", label.c_str());
  fs::remove(json_path);
  // The peers' BLAS must not be slowed by the machine's OpenBLAS overrides (they would only handicap them).
  const int rc = std::system(("env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE " + command).c_str());
  if (rc != 0 || !fs::exists(json_path)) {
    return {{"runtime", label}, {"error", "exit status " + std::to_string(rc) + " from: " + command}};
  }
  std::ifstream in(json_path);
  return json::parse(in);
}

json machine_info(const Options& o) {
  std::string cpu = command_output("grep -m1 'model name' /proc/cpuinfo | cut -d: -f2");
  while (!cpu.empty() && cpu.front() == ' ') cpu.erase(cpu.begin());
  // Peak: every thread runs the FMA loop at once; the best of five tries, as other load only lowers it.
  ThreadPool pool(o.plan.threads);
  double peak = 0;
  for (int attempt = 0; attempt < 5; ++attempt) {
    std::vector<double> per_thread(o.plan.threads);
    pool.parallel_for(o.plan.threads, [&](int64_t t) { per_thread[t] = kernels::active().measure_peak_gflops(0.2); });
    double total = 0;
    for (double g : per_thread) total += g;
    peak = std::max(peak, total);
  }
  std::time_t now = std::time(nullptr);
  char date[32];
  std::strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  const std::string source = RARM_SOURCE_DIR;
  const std::string commit = command_output("git -C " + quote(source) + " rev-parse --short HEAD 2>/dev/null");
  const bool dirty = !command_output("git -C " + quote(source) + " status --porcelain -uno 2>/dev/null").empty();
  return {{"cpu", cpu}, {"cores", std::thread::hardware_concurrency()}, {"isa", active_isa()},
          {"supported_isas", supported_isas()}, {"threads", o.plan.threads},
          {"peak_gflops", peak}, {"commit", commit + (dirty ? "+local changes" : "")}, {"date", date}};
}

double number(const json& j, const std::string& key) {
  return j.contains(key) && j[key].is_number() ? j[key].get<double>() : -1;
}

double step(const json& j, int refs) {
  const std::string key = std::to_string(refs);
  return j.contains("step_ms") && j["step_ms"].contains(key) ? j["step_ms"][key].get<double>() : -1;
}

std::string cell(double v) {
  if (v < 0) return "—";
  char buf[32];
  std::snprintf(buf, sizeof buf, v < 10 ? "%.2f" : "%.1f", v);
  return buf;
}

std::string ratio(double peer, double ours) {
  if (peer < 0 || ours <= 0) return "—";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f×", peer / ours);
  return buf;
}

double max_abs_diff(const json& run, const json& reference) {
  if (!run.contains("step_scores") || !reference.contains("step_scores")) return -1;
  const std::vector<float> a = run["step_scores"], b = reference["step_scores"];
  double worst = 0;
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) worst = std::max(worst, double{std::abs(a[i] - b[i])});
  return worst;
}

std::string markdown(const json& report, const Options& o) {
  const json& m = report["machine"];
  std::ostringstream md;
  md << "Machine: " << m["cpu"].get<std::string>() << ", " << m["cores"] << " cores; kernel set "
     << m["isa"].get<std::string>() << " (this CPU runs " << m["supported_isas"].dump() << "); "
     << o.plan.threads << " threads; commit " << m["commit"].get<std::string>() << "; "
     << m["date"].get<std::string>() << ". Measured peak f32 rate on " << o.plan.threads << " threads: "
     << cell(m["peak_gflops"].get<double>()) << " GFLOP/s. Medians of " << o.plan.runs
     << " runs after 2 warm-ups (0.3 s at least), milliseconds.\n\n";
  const int key_refs = o.plan.refs.size() > 1 ? o.plan.refs[1] : o.plan.refs.front();
  for (const json& config : report["configs"]) {
    md << "### " << config["config"].get<std::string>() << "\n\n| runtime | encoder ms/frame | ms/frame at batch 8 |";
    for (int r : o.plan.refs) md << " step M=" << r << " |";
    md << " peak RSS MiB | step M=" << key_refs << " time ÷ rarm's |\n|---|---|---|";
    for (size_t i = 0; i < o.plan.refs.size(); ++i) md << "---|";
    md << "---|---|\n";
    const json& ours = config["runs"][0];
    for (const json& r : config["runs"]) {
      md << "| " << r["runtime"].get<std::string>();
      if (r.contains("error")) {
        md << " | failed: " << r["error"].get<std::string>() << " |\n";
        continue;
      }
      md << " | " << cell(number(r, "encoder_ms")) << " | " << cell(number(r, "encoder_batch8_ms_per_frame")) << " |";
      for (int refs : o.plan.refs) md << " " << cell(step(r, refs)) << " |";
      md << " " << cell(number(r, "peak_rss_mb")) << " | " << ratio(step(r, key_refs), step(ours, key_refs)) << " |\n";
    }
    const double peak = m["peak_gflops"].get<double>();
    md << "\n";
    for (const json& r : config["runs"]) {
      if (r.contains("error") || !r.contains("encoder_batch8_gflops")) continue;
      const double encoder = number(r, "encoder_batch8_gflops"), gemm = number(r, "mlp_gemm_gflops");
      md << r["runtime"].get<std::string>() << " at batch 8: encoder " << cell(encoder) << " GFLOP/s ("
         << cell(100.0 * encoder / peak) << " % of the measured f32 peak), its MLP up-projection GEMM alone "
         << cell(gemm) << " GFLOP/s (" << cell(100.0 * gemm / peak) << " %).\n";
    }
    for (const json& r : config["runs"]) {
      if (r.contains("max_abs_diff_vs_fp32")) {
        const std::string name = r["runtime"].get<std::string>();
        md << name << ": step scores within " << r["max_abs_diff_vs_fp32"].get<double>() << " of "
           << (name.rfind("rarm", 0) == 0 ? "rarm" : "PyTorch") << " fp32.\n";
      }
    }
    md << "\n";
  }
  if (report.contains("baselines") && !report["baselines"].empty()) {
    md << "### The paper's baseline reward models (published architectures, random weights)\n\n"
       << "| baseline | encoder ms | ms/frame at batch 8 | step ms | peak RSS MiB | notes |\n|---|---|---|---|---|---|\n";
    for (const json& r : report["baselines"]) {
      md << "| " << r["runtime"].get<std::string>();
      if (r.contains("error")) {
        md << " | failed: " << r["error"].get<std::string>() << " | | | | |\n";
        continue;
      }
      std::string steps = r["step_ms"].contains("-") ? cell(r["step_ms"]["-"].get<double>()) : "";
      for (int refs : o.plan.refs) {
        if (step(r, refs) >= 0) steps += (steps.empty() ? "M=" : ", M=") + std::to_string(refs) + ": " + cell(step(r, refs));
      }
      md << " | " << cell(number(r, "encoder_ms")) << " | " << cell(number(r, "encoder_batch8_ms_per_frame"))
         << " | " << steps << " | " << cell(number(r, "peak_rss_mb")) << " | "
         << (r.contains("notes") ? r["notes"].get<std::string>() : "") << " |\n";
    }
  }
  return md.str();
}

bool wants(const Options& o, const std::string& peer) {
  return std::find(o.peers.begin(), o.peers.end(), peer) != o.peers.end();
}

int run(const Options& o) {
  if (!o.self_model.empty()) {
    const json result = measure_rarm(o.self_model, o.plan);
    std::ofstream(o.self_json) << result.dump(2);
    return 0;
  }
  fs::create_directories(o.work);
  const std::string exe = fs::read_symlink("/proc/self/exe").string();
  const std::string peers = std::string(RARM_SOURCE_DIR) + "/bench/peers";
  const std::string common = " --threads " + std::to_string(o.plan.threads) + " --runs " +
                             std::to_string(o.plan.runs) + " --refs " + join(o.plan.refs);
  json report = {{"machine", machine_info(o)}, {"configs", json::array()}, {"baselines", json::array()}};
  for (const std::string& name : o.configs) {
    const Shape& shape = find_shape(name);
    const std::string ckpt = o.work + "/" + name + ".safetensors", out = o.work + "/" + name;
    write_synthetic_checkpoint(ckpt, config_of(shape), 1);
    json runs = json::array();
    runs.push_back(run_measurement("rarm " + name, quote(exe) + " --self " + quote(ckpt) + common + " --json " +
                                                       quote(out + "-rarm.json"), out + "-rarm.json"));
    if (kernels::active().gemm_packed_bf16) {
      json bf16 = run_measurement("rarm bf16 " + name, quote(exe) + " --self " + quote(ckpt) + common +
                                                           " --bf16 1 --json " + quote(out + "-rarm-bf16.json"),
                                  out + "-rarm-bf16.json");
      bf16["max_abs_diff_vs_fp32"] = max_abs_diff(bf16, runs[0]);
      runs.push_back(bf16);
    }
    if (wants(o, "torch")) {
      for (const char* dtype : {"fp32", "bf16"}) {
        const std::string json_path = out + "-torch-" + dtype + ".json";
        runs.push_back(run_measurement("pytorch " + std::string(dtype) + " " + name,
                                       python() + " " + quote(peers + "/torch_peer.py") + " --model " + quote(ckpt) +
                                           " --dtype " + dtype + common + " --json " + quote(json_path), json_path));
      }
    }
    if (wants(o, "onnx")) {
      const std::string onnx_dir = out + "-onnx", json_path = out + "-ort.json";
      if (!fs::exists(peers + "/node_modules/onnxruntime-node")) {
        runs.push_back({{"runtime", "onnxruntime"},
                        {"error", "not installed: run `npm ci --ignore-scripts` in bench/peers"}});
      } else {
        const std::string export_cmd = python() + " " + quote(peers + "/onnx_export.py") + " --model " + quote(ckpt) +
                                       " --out " + quote(onnx_dir) + " >&2";
        const std::string ort_cmd = "node " + quote(peers + "/ort_peer.js") + " --dir " + quote(onnx_dir) + common +
                                    " --json " + quote(json_path);
        runs.push_back(run_measurement("onnxruntime " + name, export_cmd + " && " + ort_cmd, json_path));
      }
    }
    report["configs"].push_back({{"config", name}, {"runs", runs}});
  }
  if (wants(o, "baselines")) {
    for (const char* baseline : {"vip", "roboclip", "temporalot"}) {
      const std::string json_path = o.work + "/baseline-" + baseline + ".json";
      report["baselines"].push_back(run_measurement(
          std::string("baseline ") + baseline,
          python() + " " + quote(peers + "/baseline_peers.py") + " --baseline " + baseline + common + " --json " +
              quote(json_path), json_path));
    }
  }
  const std::string md = markdown(report, o);
  std::cout << md;
  if (!o.out.empty()) {
    fs::create_directories(fs::path(o.out).parent_path().empty() ? "." : fs::path(o.out).parent_path());
    std::ofstream(o.out + ".md") << md;
    std::ofstream(o.out + ".json") << report.dump(2) << "\n";
    std::fprintf(stderr, "[latency] wrote %s.md and %s.json\n", o.out.c_str(), o.out.c_str());
  }
  return 0;
}

}  // namespace
}  // namespace rarm::bench

int main(int argc, char** argv) {
  try {
    return rarm::bench::run(rarm::bench::parse(argc, argv));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "latency_vs_baselines: %s\n", e.what());
    return 1;
  }
}
