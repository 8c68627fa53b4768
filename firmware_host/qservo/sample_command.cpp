#include "sample_command.hpp"

#include <iostream>

#include "output_file.hpp"
#include "program_args.hpp"
#include "qservo/cli/exit_codes.hpp"
#include "qservo/cli/number_option.hpp"
#include "qservo/reports/sample_csv.hpp"

namespace qservo::app {

void SampleCommand::add_to(CLI::App& app) {
  command = app.add_subcommand("sample", "Sample a program's orientation curve as CSV: t,qw,qx,qy,qz,wx,wy,wz");
  command->add_option("PROGRAM", program, "program file (YAML)")->required();
  command->add_option("--rate", rate_hz, "samples per second [Hz]")
      ->required()
      ->check(decimal_number())
      ->check(CLI::Range(1e-3, 1e6));
  command->add_option("--method", method,
                      "override the program's method: squad, squad-shoemake, slerp, nlerp, euler, spring, c2");
  command
      ->add_option("--max-rows", max_rows, "refuse to write more rows than this (default 10000000, about 1 GB of CSV)")
      ->check(decimal_number())
      ->check(CLI::Range(1.0, 1e12));
}

int SampleCommand::run() const {
  const auto loaded = load_program("sample", program, method);
  if (!loaded) return exit_code_for(loaded.error().kind);
  // Bounded before the first row: the duration and the rate come from the input, the cap
  // does not (last_grid_index is exact here: end <= 1e6 s, rate <= 1e6 Hz).
  const double end_s = loaded->trajectory->end_time();
  const long long rows = last_grid_index(end_s, rate_hz) + 1;
  if (static_cast<double>(rows) > max_rows) {
    std::cerr << "qservo sample: " << program << ": --rate: " << end_s << " s at " << rate_hz << " Hz would write "
              << rows << " rows, more than --max-rows (" << static_cast<long long>(max_rows)
              << "); lower --rate, or raise --max-rows if that many rows are meant\n";
    return kExitBadInput;
  }
  std::ios::sync_with_stdio(false);
  host::write_sample_csv(std::cout, *loaded->trajectory, rate_hz);
  return stdout_written("sample") ? kExitOk : kExitRefused;
}

}  // namespace qservo::app
