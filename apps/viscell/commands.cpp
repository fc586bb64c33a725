// The command table: every subcommand is registered here, once.
#include "cli.h"

namespace cli {

std::unique_ptr<Command> make_info_command();
std::unique_ptr<Command> make_convert_command();
std::unique_ptr<Command> make_validity_command();
std::unique_ptr<Command> make_voxelize_command();
std::unique_ptr<Command> make_check_command();
std::unique_ptr<Command> make_repair_command();
std::unique_ptr<Command> make_penumbra_command();
std::unique_ptr<Command> make_visibility_command();
std::unique_ptr<Command> make_simplify_command();
std::unique_ptr<Command> make_bbc_command();
std::unique_ptr<Command> make_gpu_command();
std::unique_ptr<Command> make_validate_gpu_command();
std::unique_ptr<Command> make_density_command();
std::unique_ptr<Command> make_morph_command();
std::unique_ptr<Command> make_csg_command();
std::unique_ptr<Command> make_query_command();
std::unique_ptr<Command> make_transmittance_command();
std::unique_ptr<Command> make_shadows_command();

std::vector<std::unique_ptr<Command>> make_commands() {
  std::vector<std::unique_ptr<Command>> c;
  c.push_back(make_info_command());
  c.push_back(make_convert_command());
  c.push_back(make_validity_command());
  c.push_back(make_simplify_command());
  c.push_back(make_bbc_command());
  c.push_back(make_voxelize_command());
  c.push_back(make_density_command());
  c.push_back(make_morph_command());
  c.push_back(make_csg_command());
  c.push_back(make_transmittance_command());
  c.push_back(make_query_command());
  c.push_back(make_check_command());
  c.push_back(make_repair_command());
  c.push_back(make_penumbra_command());
  c.push_back(make_visibility_command());
  c.push_back(make_shadows_command());
  c.push_back(make_gpu_command());
  c.push_back(make_validate_gpu_command());
  return c;
}

}  // namespace cli
