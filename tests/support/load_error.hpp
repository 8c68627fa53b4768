#pragma once
// What a file loader says about a file: the located message after the file's name
// ("line:column: field: message"), or "(no error)" when it loads. For the tests of the
// device-file and program-file loaders, which check errors by their exact text.
#include <string>

#include "support/temp_file.hpp"

namespace qservo::test {

/// Writes `yaml` to a fresh file called `name` and loads it with `load(path)`.
template <typename Load>
std::string load_error(const std::string& yaml, const std::string& name, Load load) {
  TempFile f(yaml, name);
  const auto r = load(f.path());
  if (r) return "(no error)";
  const std::string& m = r.error().what();
  return m.substr(m.find(name + ":") + name.size() + 1);
}

}  // namespace qservo::test
