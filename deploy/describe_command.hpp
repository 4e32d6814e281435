// `foothold describe`: a plugin's ports and parameters, from its own declarations.
#pragma once

#include <string>
#include <vector>

namespace foothold::tools {

/// `describe [--markdown] [PLUGIN...]`: without plugins, lists those found; with, prints each
/// one's description, library, ports and parameters (type, default, range, what it is), as
/// text or as the Markdown tables of the components' READMEs. Returns the exit code.
int command_describe(const std::vector<std::string>& words);

}  // namespace foothold::tools
