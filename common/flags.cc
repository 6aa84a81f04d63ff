#include "common/flags.h"

#include <cerrno>
#include <cstdlib>
#include <sstream>

namespace xgdrl {
namespace {

Status ParseInt(const std::string& name, const std::string& text,
                int64_t* out) {
  errno = 0;
  char* end = nullptr;
  long long v = std::strtoll(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || errno == ERANGE) {
    return InvalidArgumentError("--" + name + " expects an integer, got '" +
                                text + "'");
  }
  *out = v;
  return Status::Ok();
}

Status ParseDouble(const std::string& name, const std::string& text,
                   double* out) {
  errno = 0;
  char* end = nullptr;
  double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || errno == ERANGE) {
    return InvalidArgumentError("--" + name + " expects a number, got '" +
                                text + "'");
  }
  *out = v;
  return Status::Ok();
}

}  // namespace

FlagSet::FlagSet(std::string program, std::string summary)
    : program_(std::move(program)), summary_(std::move(summary)) {}

void FlagSet::Add(Flag flag) {
  XG_CHECK(Find(flag.name) == nullptr) << "duplicate flag --" << flag.name;
  flags_.push_back(std::move(flag));
}

FlagSet::Flag* FlagSet::Find(const std::string& name) {
  for (Flag& f : flags_) {
    if (f.name == name) return &f;
  }
  return nullptr;
}

bool FlagSet::WasSet(const std::string& name) const {
  for (const Flag& f : flags_) {
    if (f.name == name) return f.was_set;
  }
  XG_CHECK(false) << "WasSet on unknown flag --" << name;
  return false;
}

void FlagSet::AddString(const std::string& name, std::string* value,
                        std::string help) {
  Add({name, Kind::kString, std::move(help), *value,
       [value](const std::string& t) {
         *value = t;
         return Status::Ok();
       }});
}

void FlagSet::AddInt(const std::string& name, int64_t* value,
                     std::string help) {
  Add({name, Kind::kInt, std::move(help), std::to_string(*value),
       [name, value](const std::string& t) {
         return ParseInt(name, t, value);
       }});
}

void FlagSet::AddDouble(const std::string& name, double* value,
                        std::string help) {
  std::ostringstream def;
  def << *value;
  Add({name, Kind::kDouble, std::move(help), def.str(),
       [name, value](const std::string& t) {
         return ParseDouble(name, t, value);
       }});
}

void FlagSet::AddBool(const std::string& name, bool* value, std::string help) {
  Flag f{name, Kind::kBool, std::move(help), *value ? "true" : "false",
         nullptr};
  f.flag = value;
  Add(std::move(f));
}

void FlagSet::AddList(const std::string& name, std::vector<std::string>* values,
                      std::string help) {
  Flag f{name, Kind::kList, std::move(help), "", nullptr};
  f.list = values;
  Add(std::move(f));
}

Status FlagSet::Parse(int argc, char** argv, int first) {
  std::vector<std::string> args;
  for (int i = first; i < argc; ++i) args.emplace_back(argv[i]);
  return Parse(args);
}

Status FlagSet::Parse(const std::vector<std::string>& args) {
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg == "--help" || arg == "-h") {
      help_requested_ = true;
      return Status::Ok();
    }
    if (arg.size() < 3 || arg.compare(0, 2, "--") != 0) {
      if (!arg.empty() && arg[0] == '-' && arg != "-") {
        return InvalidArgumentError("unknown flag '" + arg + "' (see --help)");
      }
      positional_.push_back(arg);
      continue;
    }
    std::string name = arg.substr(2);
    std::string value;
    bool has_value = false;
    if (size_t eq = name.find('='); eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
      has_value = true;
    }
    Flag* f = Find(name);
    if (f == nullptr) {
      return InvalidArgumentError("unknown flag --" + name + " (see --help)");
    }
    f->was_set = true;
    switch (f->kind) {
      case Kind::kBool:
        if (has_value) {
          if (value == "true" || value == "1") {
            *f->flag = true;
          } else if (value == "false" || value == "0") {
            *f->flag = false;
          } else {
            return InvalidArgumentError(
                "--" + name + " expects true or false, got '" + value + "'");
          }
        } else {
          *f->flag = true;
        }
        break;
      case Kind::kList:
        f->list->clear();
        if (has_value) f->list->push_back(value);
        while (i + 1 < args.size() && args[i + 1].compare(0, 2, "--") != 0) {
          f->list->push_back(args[++i]);
        }
        if (f->list->empty()) {
          return InvalidArgumentError("--" + name +
                                      " needs at least one value");
        }
        break;
      default:
        if (!has_value) {
          if (i + 1 >= args.size()) {
            return InvalidArgumentError("--" + name + " needs a value");
          }
          value = args[++i];
        }
        XG_RETURN_IF_ERROR(f->set(value));
    }
  }
  return Status::Ok();
}

std::string FlagSet::Usage() const {
  std::ostringstream out;
  out << "usage: " << program_ << " [flags]\n" << summary_ << "\n\nflags:\n";
  for (const Flag& f : flags_) {
    std::string lhs = "  --" + f.name;
    switch (f.kind) {
      case Kind::kString:
        lhs += " STR";
        break;
      case Kind::kInt:
        lhs += " INT";
        break;
      case Kind::kDouble:
        lhs += " NUM";
        break;
      case Kind::kList:
        lhs += " V...";
        break;
      case Kind::kBool:
        break;
    }
    out << lhs;
    if (lhs.size() < 26)
      out << std::string(26 - lhs.size(), ' ');
    else
      out << "\n" << std::string(26, ' ');
    out << f.help;
    if (!f.default_text.empty() && f.kind != Kind::kBool) {
      out << " (default " << f.default_text << ")";
    }
    out << "\n";
  }
  out << "  --help                  print this help\n";
  return out.str();
}

StatusOr<std::vector<double>> ParseDoubleList(const std::string& text) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    double v = 0;
    XG_RETURN_IF_ERROR(ParseDouble("list", item, &v));
    out.push_back(v);
  }
  if (out.empty()) return InvalidArgumentError("empty list '" + text + "'");
  return out;
}

}  // namespace xgdrl
