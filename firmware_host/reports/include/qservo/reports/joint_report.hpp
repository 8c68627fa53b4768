#pragma once
// Text output of joint plans (docs/reference/cli.md contracts of `qservo joints` and `qservo check`).
//
//  - Joints CSV: header `t,<axis>_deg...,<axis>_dps...` (positions, then velocity
//    feedforward, axis names from the device file), one row per plan sample, t in seconds.
//    With `extra`, two columns follow: `dropped_roll_deg` (2-axis devices: the twist about
//    the boresight the device cannot make; 0 on 3 axes) and `pointing_error_deg`.
//  - A violation is one line of `key=value` fields, in this order:
//      violation t=<s> axis=<name|all> quantity=<travel|velocity|acceleration|pointing>
//                value=<v> limit=<l> unit=<deg|deg/s|deg/s2> from=<s> to=<s>
//    t is the worst sample's time, value and limit are signed (value lies beyond limit),
//    from/to bound the run of violating samples.
#include <ostream>
#include <string>

#include "qservo/device/device_model.hpp"
#include "qservo/planning/joint_planner.hpp"

namespace qservo::host {

void write_joints_csv(std::ostream& out, const JointPlan& plan, const DeviceModel& device, bool extra = false);

[[nodiscard]] std::string format_violation(const Violation& v, const DeviceModel& device);

/// The unit a quantity is printed in.
[[nodiscard]] const char* display_unit(Quantity q) noexcept;

}  // namespace qservo::host
