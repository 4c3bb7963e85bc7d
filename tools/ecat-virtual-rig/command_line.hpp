#pragma once
// The command-line parsing both tools share: options are declared once with the variable they set,
// `parse` walks argv, and any problem (unknown option, missing or malformed value) prints the
// problem and the tool's usage to stderr and exits with status 2.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace ecat_tools {

class CommandLine {
 public:
  /// `usage` is printed after "<tool>: <problem>" on every error (one or more lines, no trailing newline).
  CommandLine(std::string tool, std::string usage) : tool_(std::move(tool)), usage_(std::move(usage)) {}

  /// `--name` without a value sets `target` to true.
  void flag(const char* name, bool& target);
  /// `--name VALUE`; the whole value must convert (no "5x", no negative value for an unsigned target).
  void option(const char* name, std::string& target);
  void option(const char* name, int& target);
  void option(const char* name, double& target);
  void option(const char* name, std::uint32_t& target);
  void option(const char* name, std::int64_t& target);
  void option(const char* name, std::size_t& target);

  void parse(int argc, char** argv) const;
  /// Prints "<tool>: <problem>" and the usage, exits 2.
  [[noreturn]] void fail(const std::string& problem) const;

 private:
  struct Entry {
    std::string name;
    bool takes_value;
    std::function<bool(const std::string&)> set;  // false: the value does not convert
  };
  template <class T>
  void add_converted(const char* name, T& target);
  std::string tool_;
  std::string usage_;
  std::vector<Entry> entries_;
};

}  // namespace ecat_tools
