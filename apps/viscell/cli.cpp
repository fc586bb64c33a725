// Shared command machinery: report, exit codes, progress, memory limits.
#include "cli.h"

#include <openssl/evp.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "geom/file_util.h"

namespace cli {

std::string sha256_hex(std::string_view bytes) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  EVP_Digest(bytes.data(), bytes.size(), md, &len, EVP_sha256(), nullptr);
  static const char* hex = "0123456789abcdef";
  std::string out;
  for (unsigned i = 0; i < len; ++i) {
    out += hex[md[i] >> 4];
    out += hex[md[i] & 15];
  }
  return out;
}

int exit_code_for(const geom::Status& s) {
  switch (s.error()) {
    case geom::Error::kOk: return kExitOk;
    case geom::Error::kInvalidArgument: return kExitUsage;
    case geom::Error::kCheckFailed: return kExitCheckFailed;
    case geom::Error::kResourceLimit: return kExitResource;
    case geom::Error::kBadInput:
    case geom::Error::kIo:
    case geom::Error::kUnsupported:
    case geom::Error::kInternal:
    case geom::Error::kCancelled: return kExitBadInput;
  }
  return kExitBadInput;
}

void print_error(const std::string& message) {
  std::string one = message;
  for (char& c : one)
    if (c == '\n' || c == '\r') c = ' ';
  std::fprintf(stderr, "error: %s\n", one.c_str());
}

int fail(const geom::Status& s) {
  print_error(s.to_string());
  return exit_code_for(s);
}

geom::Status for_flag(const std::string& flag, const geom::Status& s) {
  if (s.is_ok()) return s;
  return geom::Status(s.error(), flag + ": " + s.message(), s.loc());
}

geom::Result<uint64_t> parse_memory_size(const std::string& text) {
  auto bad = [&] {
    return geom::Status(geom::Error::kInvalidArgument,
                        "--max-memory '" + text + "': expected bytes with an optional K/M/G suffix, or a percentage");
  };
  if (text.empty()) return bad();
  size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (...) {
    return bad();
  }
  if (v < 0) return bad();
  std::string suffix = text.substr(used);
  double mult = 1;
  if (suffix == "%") {
    double ram = double(sysconf(_SC_PHYS_PAGES)) * double(sysconf(_SC_PAGE_SIZE));
    return uint64_t(ram * v / 100.0);
  }
  if (suffix == "K" || suffix == "k") mult = 1024.0;
  else if (suffix == "M" || suffix == "m") mult = 1024.0 * 1024;
  else if (suffix == "G" || suffix == "g") mult = 1024.0 * 1024 * 1024;
  else if (!suffix.empty()) return bad();
  return uint64_t(v * mult);
}

namespace {
bool g_report_shares_stderr = false;  // standard output reserved for data: the report goes to stderr
}  // namespace

geom::Status reserve_stdout_for_data_output() {
  geom::Status s = geom::reserve_stdout_for_data();
  if (s) g_report_shares_stderr = true;
  return s;
}

bool same_file(const std::string& a, const std::string& b) {
  std::error_code ec;
  return std::filesystem::exists(a, ec) && std::filesystem::exists(b, ec) && std::filesystem::equivalent(a, b, ec);
}

Run::Run(std::string command, const CommonOptions& common) : command_(std::move(command)), common_(common) {
  report_["command"] = command_;
  report_["version"] = VISCELL_VERSION;
  report_["inputs"] = nlohmann::json::array();
  report_["outputs"] = nlohmann::json::array();
  report_["timings_ms"] = nlohmann::json::object();
  report_["warnings"] = nlohmann::json::array();
  auto lim = parse_memory_size(common_.max_memory);
  memory_limit_ = lim ? *lim : 0;
}

void Run::add_input(const std::string& path, std::string_view bytes) { add_input(path, bytes, sha256_hex(bytes)); }

void Run::add_input(const std::string& path, std::string_view bytes, const std::string& sha256) {
  report_["inputs"].push_back({{"path", path}, {"bytes", bytes.size()}, {"sha256", sha256}});
}

void Run::add_output(const std::string& path, const std::string& kind) {
  nlohmann::json o = {{"path", path}, {"kind", kind}};
  if (path == "-") {  // standard output: nothing on disk to measure or hash
    o["stdout"] = true;
    report_["outputs"].push_back(o);
    return;
  }
  std::error_code ec;
  const uint64_t size = std::filesystem::file_size(path, ec);
  if (!ec) {
    o["bytes"] = size;
    // Hash what actually landed on disk, so a report identifies its outputs. SHA-256 runs at
    // 1.5 GB/s with the CPU's SHA extensions (openssl speed on the EPYC VMs) but at a few hundred
    // MB/s without them, so a large output is left to the user to hash.
    if (size <= kMaxHashedOutputBytes) {
      const auto t0 = std::chrono::steady_clock::now();
      if (auto bytes = geom::map_file(path)) o["sha256"] = sha256_hex(bytes->view());
      add_timing("hash", std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    } else {
      o["sha256"] = nullptr;
      o["sha256_skipped"] = "larger than " + std::to_string(kMaxHashedOutputBytes >> 20) + " MiB: run sha256sum on it";
    }
  }
  report_["outputs"].push_back(o);
}

void Run::add_timing(const std::string& stage, double ms) {
  auto& t = report_["timings_ms"];
  t[stage] = t.value(stage, 0.0) + ms;
}

geom::Status Run::check_memory(uint64_t bytes, const std::string& what) const {
  if (memory_limit_ == 0 || bytes <= memory_limit_) return geom::Status::ok();
  return geom::Status(geom::Error::kResourceLimit, what + " needs an estimated " + std::to_string(bytes >> 20) +
                                                       " MiB, over the --max-memory limit of " +
                                                       std::to_string(memory_limit_ >> 20) + " MiB");
}

void Run::progress(double fraction, const std::string& stage) {
  if (common_.quiet || !isatty(STDERR_FILENO)) return;
  int w = 30, filled = int(fraction * w + 0.5);
  std::fprintf(stderr, "\r%-12s [%.*s%*s] %3d%%", stage.c_str(), filled, "##############################", w - filled,
               "", int(fraction * 100 + 0.5));
  if (fraction >= 1.0) std::fprintf(stderr, "\n");
  progress_shown_ = fraction < 1.0;
}

const geom::Progress* Run::progress_sink() {
  if (!progress_sink_)
    progress_sink_ =
        std::make_unique<geom::Progress>([this](double f, const std::string& stage) { progress(f, stage); });
  return progress_sink_.get();
}

void Run::warn(const std::string& code, const std::string& message, const geom::FileLoc& where) {
  const std::string at = where.path.empty() ? std::string() : where.to_string();
  if (!common_.quiet && !(common_.json && g_report_shares_stderr))
    std::fprintf(stderr, "warning: %s%s%s\n", at.c_str(), at.empty() ? "" : ": ", message.c_str());
  report_["warnings"].push_back(
      {{"code", code}, {"message", message}, {"location", at.empty() ? nlohmann::json() : nlohmann::json(at)}});
}

void Run::warn(const geom::Warning& w) { warn(w.code, w.message, w.location); }

namespace {
// A parameter value from CLI11's strings: numbers and booleans typed.
nlohmann::json typed(const std::string& s) {
  if (s == "true") return true;
  if (s == "false") return false;
  if (!s.empty()) {
    size_t used = 0;
    try {
      long long i = std::stoll(s, &used);
      if (used == s.size()) return i;
      double d = std::stod(s, &used);
      if (used == s.size()) return d;
    } catch (...) {
    }
  }
  return s;
}
}  // namespace

namespace {
// Every option of `app` with its effective value (defaults included), and
// those of a parsed nested subcommand (`check voxelize`) under its name.
nlohmann::json collect_params(const CLI::App& app) {
  nlohmann::json params = nlohmann::json::object();
  for (const CLI::Option* opt : app.get_options()) {
    std::string name = opt->get_single_name();
    if (name.empty() || name == "help") continue;
    nlohmann::json v;
    if (opt->get_type_size() == 0) {  // a flag
      v = opt->count() > 0;
    } else if (opt->count() > 0) {
      const auto& res = opt->results();
      if (res.size() == 1 && opt->get_expected_max() <= 1) v = typed(res[0]);
      else {
        v = nlohmann::json::array();
        for (const auto& r : res) v.push_back(typed(r));
      }
    } else {
      const std::string& def = opt->get_default_str();
      v = def.empty() ? nlohmann::json(nullptr) : typed(def);
    }
    params[name] = v;
  }
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App* a) { return a->parsed(); }))
    params[sub->get_name()] = collect_params(*sub);
  return params;
}
}  // namespace

nlohmann::json Run::finish(const CLI::App& app) {
  if (progress_shown_) std::fprintf(stderr, "\n");
  nlohmann::json params = collect_params(app);
  report_["params"] = params;
  report_["timings_ms"]["total"] = clock_.ms();
  return report_;
}

}  // namespace cli
