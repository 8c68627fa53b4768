#pragma once
// The QoS of every qservo topic, the daemon's and `qservo ctl --dds`'s (docs/guide/ros2.md): ROS 2's
// default profile (RELIABLE with 10 ms of blocking, KEEP_LAST 10, VOLATILE) and XCDR1, the
// encoding Fast DDS 2.x and every ROS 2 RMW of the Humble line speak. Private to qservo::dds.
#include <dds/dds.h>

namespace qservo::dds {

/// A new QoS object; the caller deletes it (dds_delete_qos).
inline dds_qos_t* ros_default_qos() {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(10));
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 10);
  dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  const dds_data_representation_id_t xcdr1[] = {DDS_DATA_REPRESENTATION_XCDR1};
  dds_qset_data_representation(q, 1, xcdr1);
  return q;
}

}  // namespace qservo::dds
