// viscell: one binary, subcommands from the table in commands.cpp.
#include <tbb/global_control.h>

#include <cstdio>
#include <exception>
#include <iostream>
#include <optional>

#include "cli.h"
#include "geom/file_util.h"

namespace {

void add_common_options(CLI::App& app, cli::CommonOptions& c) {
  app.add_flag("--json", c.json, "print exactly one JSON report on stdout");
  app.add_flag("-q,--quiet", c.quiet, "no progress and no warnings on stderr");
  app.add_option("--threads", c.threads, "worker threads (0 = all cores); results do not depend on it")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--seed", c.seed, "seed of every random choice")->capture_default_str();
  app.add_option("--max-memory", c.max_memory,
                 "refuse (exit 4) work whose estimated memory exceeds this: bytes, K/M/G, or % of RAM")
      ->capture_default_str();
  app.add_flag("--fsync", c.fsync,
               "flush written files to the disk before renaming them into place (survives a power loss; slower)");
  app.add_flag("--developer-debug", c.developer_debug, "let exceptions escape (for debugging)");
}

std::string usage_footer() {
  return "Files: - as a mesh input reads standard input (with --in-format); NAME.EXT.gz is read\n"
         "decompressed. `convert IN -` and `repair IN -` with --out-format F, `--out - --out-format F`\n"
         "of simplify, voxelize, morph, csg, density and transmittance, and `--out-hidden -` or\n"
         "`--out-shadow -` of visibility with --out-format F write to standard output; the summary or\n"
         "--json report then goes to standard error; data is never written to a terminal.\n"
         "Outputs are written to a temporary file and renamed.\n\n"
         "Exit status: 0 success, 1 usage error, 2 bad input, 3 a check found mismatches,\n"
         "4 a resource limit would be exceeded, 5 internal error (a bug: please report it).\n"
         "`viscell help COMMAND` or `viscell COMMAND --help` explains one command.";
}

}  // namespace

int main(int argc, char** argv) {
  auto commands = cli::make_commands();
  CLI::App app{
      "viscell: geometry preprocessing and visibility (validity regions, slicemap voxelization,\n"
      "bitmask visibility, penumbra regions, watertightness repair), checked against Embree\n"
      "and exact predicates."};
  app.footer(usage_footer());
  app.require_subcommand(0, 1);
  app.set_version_flag("--version", std::string("viscell ") + VISCELL_VERSION);
  std::vector<cli::CommonOptions> common(commands.size());
  std::vector<CLI::App*> subs;
  for (size_t i = 0; i < commands.size(); ++i) {
    CLI::App* sub = app.add_subcommand(commands[i]->name(), commands[i]->summary());
    commands[i]->add_options(*sub);
    add_common_options(*sub, common[i]);
    // A command's own footer (its notes) comes before the exit statuses. CLI11 gives a new
    // subcommand its parent's footer: that one is not the command's own.
    const std::string own = sub->get_footer();
    sub->footer(own.empty() || own == usage_footer() ? usage_footer() : own + "\n\n" + usage_footer());
    subs.push_back(sub);
  }
  std::string help_topic;
  CLI::App* help = app.add_subcommand("help", "explain a command: viscell help COMMAND");
  help->add_option("command", help_topic, "the command to explain");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::cout << app.help();
    return cli::kExitOk;
  } catch (const CLI::CallForAllHelp&) {
    std::cout << app.help("", CLI::AppFormatMode::All);
    return cli::kExitOk;
  } catch (const CLI::CallForVersion&) {
    std::cout << "viscell " << VISCELL_VERSION << "\n";
    return cli::kExitOk;
  } catch (const CLI::ParseError& e) {
    // A subcommand's --help comes here too.
    if (e.get_exit_code() == 0) {
      for (CLI::App* sub : subs)
        if (sub->parsed()) {
          std::cout << sub->help();
          return cli::kExitOk;
        }
      std::cout << app.help();
      return cli::kExitOk;
    }
    cli::print_error(e.what() + std::string(" (see viscell --help)"));
    return cli::kExitUsage;
  }

  if (help->parsed()) {
    if (help_topic.empty()) {
      std::cout << app.help();
      return cli::kExitOk;
    }
    for (CLI::App* sub : subs)
      if (sub->get_name() == help_topic) {
        std::cout << sub->help();
        return cli::kExitOk;
      }
    cli::print_error("no command '" + help_topic + "' (see viscell --help)");
    return cli::kExitUsage;
  }

  for (size_t i = 0; i < commands.size(); ++i) {
    if (!subs[i]->parsed()) continue;
    const cli::CommonOptions& c = common[i];
    auto limit = cli::parse_memory_size(c.max_memory);
    if (!limit) return cli::fail(limit.status());
    std::optional<tbb::global_control> threads;
    geom::set_durable_writes(c.fsync);
    if (c.threads > 0) threads.emplace(tbb::global_control::max_allowed_parallelism, size_t(c.threads));
    cli::Run run(commands[i]->name(), c);
    auto body = [&]() -> int {
      int code = commands[i]->execute(run);
      if (c.json && (code == cli::kExitOk || code == cli::kExitCheckFailed))
        std::cout << run.finish(*subs[i]).dump(2) << "\n";
      return code;
    };
    if (c.developer_debug) return body();
    try {
      return body();
    } catch (const std::bad_alloc&) {
      cli::print_error("out of memory (try a smaller resolution or --max-memory)");
      return cli::kExitResource;
    } catch (const std::exception& e) {
      // Libraries return errors as values: an exception here is a bug, not bad input.
      cli::print_error(std::string("internal error (a bug in viscell; please report it with the command line and "
                                   "the input): ") +
                       e.what());
      return cli::kExitInternal;
    } catch (...) {
      cli::print_error("internal error (a bug in viscell; please report it with the command line and the input)");
      return cli::kExitInternal;
    }
  }
  std::cout << app.help();
  return cli::kExitUsage;
}
