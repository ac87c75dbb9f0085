#pragma once
// The QoS the DDS entities of libs/dds share (internal).
#include <dds/dds.h>

namespace trackpick::dds {

/// ROS 2's default QoS of a topic (rmw_qos_profile_default): reliable, volatile, keep last 10.
/// The caller deletes it (dds_delete_qos).
inline dds_qos_t* ros2_default_qos() {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 10);
  return q;
}

}  // namespace trackpick::dds
