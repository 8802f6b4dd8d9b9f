// Test support: run the real strapdown binary and read the CSV it writes.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <gtest/gtest.h>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

namespace strapdown::testing {

using Row = std::map<std::string, double>;

inline std::vector<Row> read_csv(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::vector<std::string> names;
  std::vector<Row> rows;
  if (!std::getline(in, line)) return rows;
  std::stringstream header(line);
  for (std::string cell; std::getline(header, cell, ',');) names.push_back(cell);
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    Row row;
    std::size_t i = 0;
    for (std::string cell; std::getline(ss, cell, ',') && i < names.size(); ++i) row[names[i]] = std::strtod(cell.c_str(), nullptr);
    rows.push_back(row);
  }
  return rows;
}

// One text column of a CSV, row by row (heading_mode: read_csv holds numbers only).
inline std::vector<std::string> read_text_column(const std::string& path, const std::string& name) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::stringstream header(line);
  std::size_t index = 0;
  for (std::string cell; std::getline(header, cell, ',') && cell != name;) ++index;
  std::vector<std::string> values;
  while (std::getline(in, line)) {
    std::stringstream row(line);
    std::string cell;
    for (std::size_t i = 0; i <= index && std::getline(row, cell, ','); ++i) {}
    values.push_back(cell);
  }
  return values;
}

// A copy of a CSV without its last `columns` columns (simulate writes the gyro columns last: the
// same recording as a compass-only one).
inline void copy_without_last_columns(const std::string& from, const std::string& to, int columns) {
  std::ifstream in(from);
  std::ofstream out(to);
  for (std::string line; std::getline(in, line);) {
    for (int i = 0; i < columns && line.rfind(',') != std::string::npos; ++i) line.erase(line.rfind(','));
    out << line << '\n';
  }
}

inline std::string strapdown_binary() { return std::string(STRAPDOWN_BINARY_DIR) + "/bin/strapdown"; }

// Runs `strapdown ARGS`, returns its exit code; stdout+stderr into *output when given.
inline int run_strapdown(const std::string& args, std::string* output = nullptr) {
  const std::string capture = std::filesystem::temp_directory_path() / ("strapdown-out-" + std::to_string(getpid()));
  const std::string command = strapdown_binary() + " " + args + " >" + capture + " 2>&1";
  const int status = std::system(command.c_str());
  if (output != nullptr) {
    std::ifstream in(capture);
    std::stringstream s;
    s << in.rdbuf();
    *output = s.str();
  }
  std::filesystem::remove(capture);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// A fresh folder per test, removed afterwards.
class TempDir {
 public:
  TempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "strapdown-test-XXXXXX").string();
    path_ = mkdtemp(pattern.data());
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  std::string file(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

// simulate -> replay through the real binary, in dir; the solution and the truth, row for row.
struct FlightRecord {
  std::vector<Row> solution;
  std::vector<Row> truth;
};

inline FlightRecord simulate_and_replay(const TempDir& dir, const std::string& simulate_args,
                                        const std::string& replay_args = "") {
  const std::string sensors = dir.file("sensors.csv"), truth = dir.file("truth.csv"), solution = dir.file("solution.csv");
  std::string out;
  EXPECT_EQ(run_strapdown("simulate " + simulate_args + " --output " + sensors + " --truth " + truth, &out), 0) << out;
  EXPECT_EQ(run_strapdown("replay --input " + sensors + " --output " + solution + " " + replay_args, &out), 0) << out;
  FlightRecord r{read_csv(solution), read_csv(truth)};
  EXPECT_EQ(r.solution.size(), r.truth.size());
  return r;
}

}  // namespace strapdown::testing
