// `foothold campaign`: one deployment run many times with parameters swept from the command
// line (seeds of a terrain, gains, solvers), as parallel processes, with a table of outcomes.
#pragma once

#include <string>
#include <vector>

namespace foothold::tools {

/// `arguments`: what follows "campaign"; each run is this executable's `run`.
/// Returns 0 when every run completed, 3 when some ended with a verdict, 1 on errors.
int command_campaign(const std::vector<std::string>& arguments);

}  // namespace foothold::tools
