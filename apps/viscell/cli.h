#pragma once
// Shared machinery of every viscell subcommand: the command table, common
// options, the JSON report, exit codes, timing, progress and memory limits.
//
// A subcommand is a `Command` (one file cmd_<name>.cpp each) registered in
// commands.cpp. main.cpp parses the command line with CLI11, then calls
// `execute()` inside one catch block (`--developer-debug` turns it off).

#include <CLI/CLI.hpp>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "geom/progress.h"
#include "geom/status.h"
#include "geom/stopwatch.h"

namespace cli {

/// Exit statuses of SPEC.md.
/// kExitInternal (not in SPEC.md's list) is an exception that escaped a
/// command: a bug, never an input's fault.
enum ExitCode : int {
  kExitOk = 0,
  kExitUsage = 1,
  kExitBadInput = 2,
  kExitCheckFailed = 3,
  kExitResource = 4,
  kExitInternal = 5
};

/// Maps a library Status to the exit status SPEC.md prescribes.
int exit_code_for(const geom::Status& s);

/// Options every command has.
struct CommonOptions {
  bool json = false;
  bool quiet = false;
  bool fsync = false;
  int threads = 0;  ///< 0 = all cores
  uint64_t seed = 1;
  std::string max_memory = "75%";  ///< bytes, with K/M/G suffix, or a percentage of RAM
  bool developer_debug = false;
};

/// One run of one command: its report and the services commands share.
class Run {
 public:
  Run(std::string command, const CommonOptions& common);

  const CommonOptions& common() const { return common_; }
  nlohmann::json& report() { return report_; }  ///< the command's own results go here

  /// Records an input in the report (path, bytes, sha256).
  void add_input(const std::string& path, std::string_view bytes);
  /// The same with its sha256 already computed (read_input_mesh hashes while it parses).
  void add_input(const std::string& path, std::string_view bytes, const std::string& sha256);
  /// Records an output file in the report (path, kind, bytes, sha256 of the written file).
  /// Lists an output with its size and, up to kMaxHashedOutputBytes, its sha256 (stage "hash").
  void add_output(const std::string& path, const std::string& kind);
  static constexpr uint64_t kMaxHashedOutputBytes = uint64_t(64) << 20;
  /// Adds `ms` to timings_ms[stage].
  void add_timing(const std::string& stage, double ms);

  /// The memory limit in bytes (from --max-memory).
  uint64_t memory_limit() const { return memory_limit_; }
  /// kResourceLimit with the estimate when `bytes` would exceed the limit.
  geom::Status check_memory(uint64_t bytes, const std::string& what) const;

  /// Progress on stderr, only when it is a terminal and --quiet is off.
  void progress(double fraction, const std::string& stage);

  /// A geom::Progress that forwards to progress(), for library calls.
  const geom::Progress* progress_sink();

  /// Warnings go to stderr as "warning: ..." and into the report.
  /// `code` is a stable identifier, `where` the file and line or byte (empty: none);
  /// the report's entry is {code, message, location} (location "path:line", or null).
  void warn(const std::string& code, const std::string& message, const geom::FileLoc& where = {});
  void warn(const geom::Warning& w);

  /// Fills params from the parsed options of `app`, timings_ms.total, and
  /// returns the finished report.
  nlohmann::json finish(const CLI::App& app);

 private:
  std::string command_;
  CommonOptions common_;
  nlohmann::json report_;
  uint64_t memory_limit_ = 0;
  geom::Stopwatch clock_;  ///< since the run started
  bool progress_shown_ = false;
  std::unique_ptr<geom::Progress> progress_sink_;
};

/// Times a stage into run.add_timing on destruction.
class StageTimer {
 public:
  StageTimer(Run& run, std::string stage) : run_(run), stage_(std::move(stage)) {}
  ~StageTimer() { run_.add_timing(stage_, clock_.ms()); }

 private:
  Run& run_;
  std::string stage_;
  geom::Stopwatch clock_;
};

class Command {
 public:
  virtual ~Command() = default;
  virtual const char* name() const = 0;
  virtual const char* summary() const = 0;
  /// Declares the command's options and positionals (with defaults captured).
  virtual void add_options(CLI::App& app) = 0;
  /// Runs the command; returns its exit status. Errors are returned, not thrown.
  virtual int execute(Run& run) = 0;
};

/// The command table (commands.cpp), in the order `viscell --help` lists them.
std::vector<std::unique_ptr<Command>> make_commands();

/// Prints "error: <message>" as one line on stderr.
void print_error(const std::string& message);
/// Reports a failed Status: prints it and returns its exit status.
int fail(const geom::Status& s);
/// The library's error with the command-line flag that set the value in
/// front: "--mode: unknown voxelization mode 'x' (...)". Libraries speak
/// their own vocabulary; the app says which flag it came from.
geom::Status for_flag(const std::string& flag, const geom::Status& s);

/// Parses a memory size: "123", "64K", "512M", "8G", "75%" (of physical RAM).
geom::Result<uint64_t> parse_memory_size(const std::string& text);

/// Hex SHA-256 of a byte string (OpenSSL), for the report's inputs and outputs.
std::string sha256_hex(std::string_view bytes);

/// Resolves `path` and `other` to the same file (both must exist).
bool same_file(const std::string& a, const std::string& b);

/// geom::reserve_stdout_for_data for a "-" output, noted so that a --json
/// report, which then goes to standard error, is the only thing written
/// there: warnings are in the report, not also printed as lines.
geom::Status reserve_stdout_for_data_output();

}  // namespace cli
