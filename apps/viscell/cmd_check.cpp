// `viscell check <name> ...`: recompute a result with the Embree reference
// and report mismatches, each classified exactly. Dispatches to the named
// checks (check_<name>.cpp), whose options live on nested subcommands.
#include "cli.h"

namespace cli {

std::unique_ptr<Command> make_voxelize_check();    // check_voxelize.cpp
std::unique_ptr<Command> make_visibility_check();  // check_visibility.cpp
std::unique_ptr<Command> make_shadows_check();     // check_shadows.cpp

namespace {

class CheckCommand : public Command {
 public:
  CheckCommand() {
    checks_.push_back(make_voxelize_check());
    checks_.push_back(make_visibility_check());
    checks_.push_back(make_shadows_check());
  }
  const char* name() const override { return "check"; }
  const char* summary() const override { return "recompute with the Embree reference and report mismatches"; }
  void add_options(CLI::App& app) override {
    app.require_subcommand(1, 1);
    for (auto& c : checks_) {
      CLI::App* sub = app.add_subcommand(c->name(), c->summary());
      // Common options (--json, --threads, ...) belong to `check`: let them through.
      sub->fallthrough();
      c->add_options(*sub);
      subs_.push_back(sub);
    }
  }
  int execute(Run& run) override {
    for (size_t i = 0; i < checks_.size(); ++i)
      // Run::finish reports the named check's options under params.<name>.
      if (subs_[i]->parsed()) return checks_[i]->execute(run);
    print_error("check: name what to check (voxelize, visibility, shadows)");
    return kExitUsage;
  }

 private:
  std::vector<std::unique_ptr<Command>> checks_;
  std::vector<CLI::App*> subs_;
};

}  // namespace

std::unique_ptr<Command> make_check_command() { return std::make_unique<CheckCommand>(); }

}  // namespace cli
