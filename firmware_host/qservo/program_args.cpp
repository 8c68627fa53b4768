#include "program_args.hpp"

#include <iostream>

#include "qservo/config/program_file.hpp"

namespace qservo::app {

Expected<LoadedProgram> load_program(const std::string& command, const std::string& path,
                                     const std::string& method_name) {
  auto program = host::load_program_file(path);
  if (!program) {
    std::cerr << "qservo " << command << ": " << program.error().what() << "\n";
    return program.error();
  }
  Method method = program->method;
  if (!method_name.empty()) {
    const auto m = parse_method(method_name);
    if (!m) {
      std::cerr << "qservo " << command << ": --method: " << m.error().what() << "\n";
      return m.error();
    }
    method = *m;
  }
  auto trajectory = build_trajectory(*program, method);
  if (!trajectory) {
    std::cerr << "qservo " << command << ": " << path << ": " << trajectory.error().what() << "\n";
    return trajectory.error();
  }
  return LoadedProgram{std::move(*program), std::move(*trajectory)};
}

}  // namespace qservo::app
