#include "campaign.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <stdexcept>

#include "foothold/runtime/deployment.hpp"
#include "foothold/runtime/executor.hpp"

namespace foothold::tools {
namespace {

/// One --set: a name and the values it takes over the campaign (one value: every run).
struct Sweep {
  std::string name;
  std::vector<std::string> values;
};

/// "a..b" (integers, either direction), "v1,v2,...", or one value.
std::vector<std::string> expand(const std::string& text, const std::string& name) {
  static const std::regex range(R"((-?\d+)\.\.(-?\d+))");
  std::smatch m;
  std::vector<std::string> values;
  if (std::regex_match(text, m, range)) {
    const long from = std::stol(m[1]), to = std::stol(m[2]);
    if (std::labs(to - from) > 100000) throw std::invalid_argument("--set " + name + ": range too long");
    for (long v = from;; v += from <= to ? 1 : -1) {
      values.push_back(std::to_string(v));
      if (v == to) break;
    }
  } else {
    std::stringstream list(text);
    for (std::string v; std::getline(list, v, ',');) values.push_back(v);
    if (values.empty()) values.push_back("");
  }
  return values;
}

struct Outcome {
  std::string assignments;   // "seed=3 stack.kp_com=20"
  int exit_code = -1;
  std::string result;        // completed / fall / error
  double end_time = 0.0;     // simulated s at which the run ended
  std::string cause;         // the verdict or the error
  double com_rms = -1.0;     // m (walk_recorder), -1: not reported
  double solver_max = -1.0;  // us, worst update of the component named "solver"
  std::string log;
};

double number_after(const std::string& text, const std::regex& pattern) {
  std::smatch m;
  return std::regex_search(text, m, pattern) ? std::stod(m[1]) : -1.0;
}

void interpret(Outcome& o) {
  static const std::regex run_line(R"(run: (\d+) ticks \(([0-9.]+) s simulated\))");
  static const std::regex verdict(R"(verdict: ([^\n]*))");
  static const std::regex failed(R"(FAILED: ([^\n]*))");
  static const std::regex com(R"(CoM error, all +RMS ([0-9.eE+-]+) m)");
  static const std::regex solver(R"(\n  solver +\S+ +\S+ +updates \d+ +p50 +[0-9.]+ us +p99 +[0-9.]+ us +max +([0-9.]+) us)");
  std::smatch m;
  if (std::regex_search(o.log, m, run_line)) o.end_time = std::stod(m[2]);
  o.com_rms = number_after(o.log, com);
  o.solver_max = number_after(o.log, solver);
  if (o.exit_code == 0) {
    o.result = "completed";
  } else if (o.exit_code == 3 && std::regex_search(o.log, m, verdict)) {
    o.result = "fall";
    o.cause = m[1];
  } else {
    o.result = "error";
    if (std::regex_search(o.log, m, failed)) o.cause = m[1];
    else {
      // The last line that says something (an exception's message, a usage error).
      std::string last;
      std::stringstream lines(o.log);
      for (std::string line; std::getline(lines, line);)
        if (!line.empty()) last = line;
      o.cause = last;
    }
  }
}

std::string csv_field(const std::string& text) {
  std::string out = "\"";
  for (char c : text) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

struct Running {
  pid_t pid;
  std::size_t index;
  std::string log_path;
};

}  // namespace

int command_campaign(const std::vector<std::string>& arguments) {
  std::vector<std::string> sets;
  std::string deployment_path, csv_path = "campaign.csv";
  int jobs = 2;
  for (std::size_t i = 0; i < arguments.size(); ++i) {
    const std::string& word = arguments[i];
    auto value = [&]() -> const std::string& {
      if (i + 1 >= arguments.size()) throw std::invalid_argument(word + " needs a value");
      return arguments[++i];
    };
    if (word == "--set") sets.push_back(value());
    else if (word == "--jobs") jobs = std::max(1, std::atoi(value().c_str()));
    else if (word == "--csv") csv_path = value();
    else if (word.rfind("--", 0) == 0) throw std::invalid_argument("unknown option " + word);
    else if (deployment_path.empty()) deployment_path = word;
    else throw std::invalid_argument("campaign takes one deployment file");
  }
  if (deployment_path.empty()) throw std::invalid_argument("campaign needs a deployment file");

  std::vector<Sweep> sweeps;
  std::size_t runs = 1;
  for (const auto& set : sets) {
    const auto equals = set.find('=');
    if (equals == std::string::npos) throw std::invalid_argument("--set '" + set + "': expected NAME=VALUES");
    Sweep sweep{set.substr(0, equals), expand(set.substr(equals + 1), set.substr(0, equals))};
    if (sweep.values.size() > 1) {
      if (runs > 1 && sweep.values.size() != runs)
        throw std::invalid_argument("--set " + sweep.name + ": " + std::to_string(sweep.values.size()) +
                                    " values, the other sweeps have " + std::to_string(runs) +
                                    " (swept values go together, run by run)");
      runs = sweep.values.size();
    }
    sweeps.push_back(sweep);
  }
  // The first run must configure (file, args, components, parameters) before any starts.
  runtime::DeploymentOverrides check;
  for (const auto& sweep : sweeps) check.add(sweep.name + "=" + sweep.values.front());
  const runtime::Deployment deployment = runtime::load_deployment(deployment_path, check);
  {
    runtime::ExecutorOptions options;
    options.use_dds = false;
    options.verbose = false;
    runtime::Executor executor(deployment, options);
    executor.setup();
  }

  char folder_template[] = "/tmp/foothold-campaign-XXXXXX";
  const char* folder = mkdtemp(folder_template);
  if (!folder) throw std::runtime_error("campaign: cannot create a temporary folder");
  std::vector<Outcome> outcomes(runs);
  std::vector<std::vector<std::string>> commands(runs);
  for (std::size_t r = 0; r < runs; ++r) {
    std::vector<std::string>& words = commands[r];
    words = {"/proc/self/exe", "run", "--quiet", "--no-progress"};
    for (const auto& sweep : sweeps) {
      const std::string& v = sweep.values.size() > 1 ? sweep.values[r] : sweep.values.front();
      words.push_back("--set");
      words.push_back(sweep.name + "=" + v);
      if (sweep.values.size() > 1) outcomes[r].assignments += (outcomes[r].assignments.empty() ? "" : " ") + sweep.name + "=" + v;
    }
    // Files a component writes (an `output` parameter: the walk recorder) go to the
    // campaign's folder, one set per run, instead of overwriting each other.
    for (const auto& process : deployment.processes)
      for (const auto& component : process.components)
        if (component.parameters.count("output")) {
          words.push_back("--set");
          words.push_back(component.name + ".output=" + folder + "/run" + std::to_string(r) + "_" + component.name);
        }
    words.push_back(deployment_path);
  }

  std::printf("campaign: %zu runs of %s, %d at a time (logs in %s)\n", runs, deployment_path.c_str(), jobs, folder);
  std::vector<Running> running;
  std::vector<int> slot_free(static_cast<std::size_t>(jobs), 1);
  std::map<pid_t, int> slot_of;
  std::size_t next = 0, done = 0;
  while (done < runs) {
    while (next < runs && static_cast<int>(running.size()) < jobs) {
      const int slot = static_cast<int>(std::find(slot_free.begin(), slot_free.end(), 1) - slot_free.begin());
      slot_free[static_cast<std::size_t>(slot)] = 0;
      const std::string log = std::string(folder) + "/run" + std::to_string(next) + ".log";
      // Each concurrent run has a DDS domain of its own: a run that ends with a verdict tells
      // the executors of its domain to stop, and must not stop its neighbour.
      std::vector<std::string> words = commands[next];
      words.insert(words.begin() + 2, {"--domain", std::to_string(200 + slot)});
      std::fflush(stdout);   // or the child writes our pending output into its log
      const pid_t pid = fork();
      if (pid < 0) throw std::runtime_error("campaign: fork failed");
      if (pid == 0) {
        FILE* out = std::freopen(log.c_str(), "w", stdout);
        if (!out || dup2(fileno(stdout), 2) < 0) _exit(127);
        std::vector<char*> argv;
        for (auto& w : words) argv.push_back(w.data());
        argv.push_back(nullptr);
        execv("/proc/self/exe", argv.data());
        _exit(127);
      }
      running.push_back({pid, next, log});
      slot_of[pid] = slot;
      ++next;
    }
    int status = 0;
    const pid_t pid = wait(&status);
    if (pid < 0) break;
    auto it = std::find_if(running.begin(), running.end(), [pid](const Running& r) { return r.pid == pid; });
    if (it == running.end()) continue;
    Outcome& o = outcomes[it->index];
    o.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    std::ifstream in(it->log_path);
    std::stringstream text;
    text << in.rdbuf();
    o.log = text.str();
    interpret(o);
    ++done;
    std::printf("[%zu/%zu] %-28s %-9s %s\n", done, runs, o.assignments.c_str(), o.result.c_str(),
                o.result == "completed" ? "" : o.cause.substr(0, 90).c_str());
    std::fflush(stdout);
    slot_free[static_cast<std::size_t>(slot_of[pid])] = 1;
    running.erase(it);
  }

  std::size_t completed = 0, falls = 0;
  std::printf("\n%-28s %-9s %9s %11s %12s  %s\n", "RUN", "RESULT", "END s", "CoM RMS m", "SOLVER MAX us", "CAUSE");
  for (const auto& o : outcomes) {
    completed += o.result == "completed";
    falls += o.result == "fall";
    std::printf("%-28s %-9s %9.3f %11s %12s  %s\n", o.assignments.c_str(), o.result.c_str(), o.end_time,
                o.com_rms < 0 ? "-" : std::to_string(o.com_rms).substr(0, 8).c_str(),
                o.solver_max < 0 ? "-" : std::to_string(o.solver_max).substr(0, 8).c_str(),
                o.cause.c_str());
  }
  std::printf("\ncompleted %zu of %zu (%.1f %%), %zu falls, %zu errors\n", completed, runs,
              100.0 * static_cast<double>(completed) / static_cast<double>(runs), falls,
              runs - completed - falls);
  std::ofstream csv(csv_path);
  csv << "run,result,end_time_s,com_rms_m,solver_max_us,exit_code,cause\n";
  for (const auto& o : outcomes)
    csv << csv_field(o.assignments) << ',' << o.result << ',' << o.end_time << ','
        << (o.com_rms < 0 ? std::string() : std::to_string(o.com_rms)) << ','
        << (o.solver_max < 0 ? std::string() : std::to_string(o.solver_max)) << ',' << o.exit_code
        << ',' << csv_field(o.cause) << '\n';
  if (!csv) throw std::runtime_error(csv_path + ": cannot write the table");
  std::printf("table: %s\n", csv_path.c_str());
  return completed == runs ? 0 : (completed + falls == runs ? 3 : 1);
}

}  // namespace foothold::tools
