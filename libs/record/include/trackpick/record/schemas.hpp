#pragma once
/// @file The channel registry: the topics a trackpick recording and live view carry, each with
/// its schema. Messages are JSON; the schemas are JSON Schema documents named after the
/// Foxglove message types (foxglove.FrameTransforms, foxglove.PoseInFrame,
/// foxglove.CompressedImage, foxglove.SceneUpdate, foxglove.Log), so a standard viewer
/// (Foxglove, Lichtblick) draws them in its 3-D, image, plot and log panels without plugins;
/// trackpick's own types (joint states, control status, part events) are plain JSON a plot or
/// raw-message panel reads by field path.
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "trackpick/record/recorder.hpp"

namespace trackpick::record {

namespace topics {
inline constexpr std::string_view kJointStates = "/joint_states";
inline constexpr std::string_view kJointCommands = "/joint_commands";
inline constexpr std::string_view kToolPose = "/tool_pose";
inline constexpr std::string_view kControlStatus = "/control/status";
inline constexpr std::string_view kTf = "/tf";
inline constexpr std::string_view kScene = "/scene";
inline constexpr std::string_view kEvents = "/events";
inline constexpr std::string_view kPartOutcomes = "/parts/outcome";
inline constexpr std::string_view kKinectRgb = "/kinect/rgb";
inline constexpr std::string_view kKinectDepth = "/kinect/depth";
inline constexpr std::string_view kKinectCalibration = "/kinect/calibration";
inline constexpr std::string_view kKinectDetections = "/kinect/detections";
inline constexpr std::string_view kKinectAnnotations = "/kinect/annotations";
inline constexpr std::string_view kWebcam = "/webcam/image";
inline constexpr std::string_view kWebcamCalibration = "/webcam/calibration";
inline constexpr std::string_view kWebcamSightings = "/webcam/sightings";
inline constexpr std::string_view kWebcamAnnotations = "/webcam/annotations";
inline constexpr std::string_view kCameraTf = "/tf_cameras";
inline constexpr std::string_view kDetectionScene = "/detections/scene";
inline constexpr std::string_view kGraspVerdict = "/grasp/verdict";
inline constexpr std::string_view kPartStates = "/parts/state";
inline constexpr std::string_view kKinectLocalizations = "/kinect/localizations";
inline constexpr std::string_view kInterception = "/tracking/interception";
inline constexpr std::string_view kInterceptionScene = "/tracking/scene";
}  // namespace topics

/// Channel of a trackpick.JointState (name, position [rad], velocity [rad/s], effort [N m]).
ChannelSpec joint_state_channel(std::string topic = std::string(topics::kJointStates));
/// Channel of a trackpick.ControlStatus (skill, safety, following error, cycle timing, speed).
ChannelSpec control_status_channel();
/// Channel of a foxglove.PoseInFrame.
ChannelSpec pose_in_frame_channel(std::string topic);
/// Channel of a foxglove.FrameTransforms.
ChannelSpec frame_transforms_channel(std::string topic = std::string(topics::kTf));
/// Channel of a foxglove.SceneUpdate (boxes, spheres, arrows, text).
ChannelSpec scene_update_channel(std::string topic = std::string(topics::kScene));
/// Channel of a foxglove.CompressedImage (base64 data in JSON, "jpeg" or "png").
ChannelSpec compressed_image_channel(std::string topic);
/// Channel of a foxglove.RawImage (base64 data in JSON; encodings "rgb8", "16UC1", "32FC1", ...).
ChannelSpec raw_image_channel(std::string topic);
/// Channel of a foxglove.CameraCalibration (pinhole intrinsics, plumb_bob distortion).
ChannelSpec camera_calibration_channel(std::string topic);
/// Channel of a foxglove.ImageAnnotations (outlines and labels drawn on an image).
ChannelSpec image_annotations_channel(std::string topic);
/// Channel of a trackpick.Detections (one recognition of a Kinect frame: every detection with
/// type, pose, scores and the cluster's box in the image).
ChannelSpec detections_channel();
/// Channel of a trackpick.WebcamSighting (one eye-in-hand tracking look of the wrist webcam).
ChannelSpec webcam_sighting_channel();
/// Channel of a trackpick.Localizations (the parts located in one Kinect frame of the eye-to-hand
/// tracking: position, height and footprint of every blob).
ChannelSpec localizations_channel();
/// Channel of a trackpick.Interception (one period of a tracking interception: the filter's
/// estimate of the part, the tool's target and the predicted rendezvous).
ChannelSpec interception_channel();
/// Channel of a trackpick.GraspVerdict (the grasp verifier's verdict after a grasp).
ChannelSpec grasp_verdict_channel();
/// Channel of a trackpick.PartState (one part's state change and the parts in flight).
ChannelSpec part_state_channel();
/// Channel of a foxglove.Log (stops, faults, outcomes as log lines).
ChannelSpec log_channel(std::string topic = std::string(topics::kEvents));
/// Channel of a trackpick.PartOutcome (one message per part when it is done).
ChannelSpec part_outcome_channel();

/// `data` in base64 (RFC 4648, with padding): how JSON carries a bytes field.
std::string base64(std::span<const std::uint8_t> data);
/// `{"sec":S,"nsec":N}` for `t_ns`.
std::string json_time(std::uint64_t t_ns);
/// A foxglove.Log message (level: 1 debug, 2 info, 3 warning, 4 error, 5 fatal).
std::string log_message(std::uint64_t t_ns, int level, std::string_view name,
                        std::string_view text);

}  // namespace trackpick::record
