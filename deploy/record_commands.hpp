// `foothold record info|diff` and `foothold view` (record_commands.cpp).
#pragma once
#include <string>
#include <vector>

namespace foothold::tools {
/// `record info FILE` / `record diff A B`; `words` starts after "record". Returns the exit code.
int command_record(const std::vector<std::string>& words);
/// `view FILE.mcap` -> a self-contained HTML replay page (`output`, default FILE.html), with
/// every `every`-th tick of the drawn channels.
int command_view(const std::vector<std::string>& positional, const std::string& output, int every);
}  // namespace foothold::tools
