#include "command_line.hpp"

#include <charconv>
#include <cstdio>
#include <cstdlib>

namespace ecat_tools {

namespace {
// std::from_chars over the whole text: rejects "", "5x", " 5", and (for unsigned types) "-1".
template <class T>
bool convert(const std::string& text, T& out) {
  const char* first = text.data();
  const char* last = text.data() + text.size();
  T value{};
  const auto [end, error] = std::from_chars(first, last, value);
  if (error != std::errc{} || end != last || text.empty()) return false;
  out = value;
  return true;
}
}  // namespace

void CommandLine::flag(const char* name, bool& target) {
  entries_.push_back({name, false, [&target](const std::string&) { return target = true; }});
}

void CommandLine::option(const char* name, std::string& target) {
  entries_.push_back({name, true, [&target](const std::string& v) {
                        target = v;
                        return true;
                      }});
}

void CommandLine::option(const char* name, int& target) { add_converted(name, target); }
void CommandLine::option(const char* name, double& target) { add_converted(name, target); }
void CommandLine::option(const char* name, std::uint32_t& target) { add_converted(name, target); }
void CommandLine::option(const char* name, std::int64_t& target) { add_converted(name, target); }
void CommandLine::option(const char* name, std::size_t& target) { add_converted(name, target); }

template <class T>
void CommandLine::add_converted(const char* name, T& target) {
  entries_.push_back({name, true, [&target](const std::string& v) { return convert(v, target); }});
}

void CommandLine::parse(int argc, char** argv) const {
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const Entry* entry = nullptr;
    for (const Entry& e : entries_)
      if (e.name == arg) entry = &e;
    if (entry == nullptr) fail("unknown argument " + arg);
    std::string value;
    if (entry->takes_value) {
      if (i + 1 >= argc) fail(arg + " needs a value");
      value = argv[++i];
    }
    if (!entry->set(value)) fail("bad value for " + arg + ": \"" + value + "\"");
  }
}

void CommandLine::fail(const std::string& problem) const {
  std::fprintf(stderr, "%s: %s\n%s\n", tool_.c_str(), problem.c_str(), usage_.c_str());
  std::exit(2);
}

}  // namespace ecat_tools
