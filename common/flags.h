// A small command-line flag parser shared by every xgdrl tool.
//
//   FlagSet flags("xgdrl-env rollout", "Runs CarRacing episodes.");
//   int64_t seed = 0;
//   flags.AddInt("seed", &seed, "track seed");
//   Status s = flags.Parse(argc, argv);   // argv[0..] are the arguments only
//   if (flags.help_requested()) { std::cout << flags.Usage(); return 0; }
//
// Accepts "--name value" and "--name=value"; boolean flags take no value
// ("--no-render"). List flags consume values up to the next "--flag". Unknown
// flags, missing values and unparsable numbers are an InvalidArgument error.
// Positional arguments are collected in positional().
#ifndef XGDRL_COMMON_FLAGS_H_
#define XGDRL_COMMON_FLAGS_H_

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "common/status.h"

namespace xgdrl {

class FlagSet {
 public:
  FlagSet(std::string program, std::string summary);

  // Each Add* binds a flag to a variable that holds its default value.
  void AddString(const std::string& name, std::string* value, std::string help);
  void AddInt(const std::string& name, int64_t* value, std::string help);
  void AddDouble(const std::string& name, double* value, std::string help);
  void AddBool(const std::string& name, bool* value, std::string help);
  void AddList(const std::string& name, std::vector<std::string>* values,
               std::string help);

  // Parses args (without the program name). "--help"/"-h" sets
  // help_requested() and stops parsing with OK.
  Status Parse(const std::vector<std::string>& args);
  Status Parse(int argc, char** argv, int first = 1);

  bool help_requested() const { return help_requested_; }
  // True if the flag was given on the command line.
  bool WasSet(const std::string& name) const;
  const std::vector<std::string>& positional() const { return positional_; }
  std::string Usage() const;

 private:
  enum class Kind { kString, kInt, kDouble, kBool, kList };
  struct Flag {
    std::string name;
    Kind kind;
    std::string help;
    std::string default_text;
    std::function<Status(const std::string&)> set;
    std::vector<std::string>* list = nullptr;
    bool* flag = nullptr;
    bool was_set = false;
  };
  Flag* Find(const std::string& name);
  void Add(Flag flag);

  std::string program_;
  std::string summary_;
  std::vector<Flag> flags_;
  std::vector<std::string> positional_;
  bool help_requested_ = false;
};

// Parses "a,b,c" into doubles; InvalidArgument on a bad element.
StatusOr<std::vector<double>> ParseDoubleList(const std::string& text);

}  // namespace xgdrl

#endif  // XGDRL_COMMON_FLAGS_H_
