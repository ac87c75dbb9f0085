#!/usr/bin/env python3
"""Writes the seed corpora of the loader harnesses into tests/fuzz/corpus/<harness>/: the
repository's own data files plus small hand-made inputs (valid ones that reach deep into each
reader, and edge cases). Run from anywhere; rewrites only the files it names. The regression
inputs (tests/fuzz/regression/) are not touched."""
import json
import os
import shutil
import struct

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DATA = os.path.join(ROOT, "data")
CORPUS = os.path.join(ROOT, "tests", "fuzz", "corpus")


def put(harness, name, content):
    d = os.path.join(CORPUS, harness)
    os.makedirs(d, exist_ok=True)
    mode = "wb" if isinstance(content, bytes) else "w"
    with open(os.path.join(d, name), mode) as f:
        f.write(content)


def data(rel, binary=False):
    with open(os.path.join(DATA, rel), "rb" if binary else "r") as f:
        return f.read()


def fnv1a(b):
    h = 0xCBF29CE484222325
    for c in b:
        h = ((h ^ c) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return h


# --- YAML in general and the YAML loaders -------------------------------------------------
put("config_yaml", "cell.yaml", data("cell.yaml"))
put("config_yaml", "safety.yaml", data("control/safety.yaml"))
put("config_yaml", "anchors.yaml", "a: &x [1, 2, 3]\nb: *x\nc: {d: !!float 1e309, e: .nan}\n")
put("config_yaml", "scalars.yaml", "- ~\n- true\n- 0x10\n- -.inf\n- '1.5'\n- [1, [2, [3]]]\n")

robot = data("robot/iceira_arm_one.yaml")
put("robot_yaml", "iceira_arm_one.yaml", robot)
put("robot_yaml", "empty.yaml", "")
put("robot_yaml", "not_a_map.yaml", "- 1\n- 2\n")

URDF_JOINT = ("<joint name='j{i}' type='revolute'><parent link='{p}'/><child link='l{i}'/>"
              "<origin xyz='0 0 0.1' rpy='0 0 0'/><axis xyz='0 0 1'/>{limit}</joint>\n")
URDF_LINK = ("<link name='l{i}'><inertial><origin xyz='0 0 0.05'/><mass value='1'/>"
             "<inertia ixx='0.01' ixy='0' ixz='0' iyy='0.01' iyz='0' izz='0.01'/></inertial></link>\n")


def urdf(n, limit=True):
    s = "<?xml version='1.0'?>\n<robot name='two'>\n<link name='base'/>\n"
    for i in range(1, n + 1):
        lim = "<limit lower='-2' upper='2' effort='10' velocity='1'/>" if limit else ""
        s += URDF_LINK.format(i=i) + URDF_JOINT.format(i=i, p="base" if i == 1 else f"l{i-1}",
                                                       limit=lim)
    return s + "</robot>\n"


put("robot_urdf", "two_joints.urdf", urdf(2))
put("robot_urdf", "joint_without_limits.urdf", urdf(1, limit=False))
put("robot_urdf", "no_robot.urdf", "<?xml version='1.0'?><robat/>")

put("safety_yaml", "safety.yaml", data("control/safety.yaml"))
put("safety_yaml", "empty_map.yaml", "{}\n")

put("operation_db", "grasps.yaml", data("grasps.yaml"))
put("operation_db", "no_grasps.yaml", "grasps: []\n")

put("parts", "parts.yaml", data("parts/parts.yaml"))
put("parts", "missing_mesh.yaml", "parts:\n  - name: ghost\n    mesh: ghost.stl\n")

put("cell_file", "cell.yaml", data("cell.yaml"))
put("cell_file", "robot_only.yaml", "robot:\n  file: robot/iceira_arm_one.yaml\n")

put("cell_tuning", "cell_tuning.yaml", data("cell_tuning.yaml"))
put("cell_tuning", "some_sections.yaml",
    "tracking: {hover_height_m: 0.07, belt_plane_correction: false}\n"
    "eye_in_hand: {updates: {min_updates: 4}, belt_edge: {votes: 80}}\n"
    "localization: {mode: centroid_median_depth}\n")
put("cell_tuning", "wrong.yaml",
    "kalman: {sigma_pos_m: .nan}\nstatic: {recognition_attempts: 2.5}\ntrackng: 1\n")

put("camera_file", "kinect.yaml",
    "fx: 525\nfy: 525\ncx: 319.5\ncy: 239.5\nwidth: 640\nheight: 480\ndepth_unit: mm\n"
    "T_base_camera:\n  position: [0.5, 0, 1.2]\n  rotvec: [3.14159, 0, 0]\n"
    "working_area:\n  min: [0.2, -0.4, -0.05]\n  max: [0.9, 0.4, 0.3]\n")
put("camera_file", "zero_focal.yaml", "fx: 0\nfy: 525\ncx: 319.5\ncy: 239.5\nwidth: 640\nheight: 480\n")

# --- OpenCV FileStorage calibration files (first byte picks the reader) ---------------------
M4 = ("!!opencv-matrix\n   rows: 4\n   cols: 4\n   dt: d\n   data: [ 1., 0., 0., 0.05, 0., 1., 0.,"
      " 0., 0., 0., 1., 0.1, 0., 0., 0., 1. ]\n")
put("calibration", "intrinsics.yaml",
    "\x00%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\ncamera_matrix: !!opencv-matrix\n"
    "   rows: 3\n   cols: 3\n   dt: d\n   data: [ 525., 0., 319.5, 0., 525., 239.5, 0., 0., 1. ]\n"
    "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n"
    "   data: [ 0.1, -0.2, 0., 0., 0.05 ]\nrms: 0.3\nimages_used: 12\n")
put("calibration", "extrinsics.yaml",
    "\x01%YAML:1.0\n---\ncamera: webcam\nparent: flange\nT_flange_camera: " + M4 +
    "rms_px: 0.4\nviews: 15\n")
put("calibration", "pose.yaml", "\x02%YAML:1.0\n---\nT_flange_camera: " + M4)
put("calibration", "bad_rows.yaml", "\x02%YAML:1.0\n---\nT_flange_camera: !!opencv-matrix\n"
    "   rows: 3\n   cols: 4\n   dt: d\n   data: [ 1., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1., 0. ]\n")

# --- meshes ---------------------------------------------------------------------------------
for stl in ("bracket.stl", "hexbar.stl"):
    put("stl", stl, data("parts/" + stl, binary=True))
    put("mesh", stl, b"\x00" + data("parts/" + stl, binary=True))
put("stl", "zero_triangles.stl", b"\x00" * 80 + struct.pack("<I", 0))
put("stl", "count_too_large.stl", b"\x00" * 80 + struct.pack("<I", 1000) + b"\x00" * 50)
put("mesh", "ascii.stl",
    b"\x00solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 10 0 0\nvertex 0 10 0\n"
    b"endloop\nendfacet\nendsolid t\n")
put("mesh", "square.obj", b"\x01v 0 0 0\nv 10 0 0\nv 10 10 0\nv 0 10 0\nf 1 2 3 4\n")
put("mesh", "bad_index.obj", b"\x01v 0 0 0\nv 1 0 0\nf 1 2 9\n")
put("mesh", "triangle.ply",
    b"\x02ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
    b"property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
    b"0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")

# --- binary model DB (first byte: 0 = file as is, 1 = payload wrapped with a valid header) ---
def model_db_payload():
    p = struct.pack("<dd", 1.0, 20.0) + struct.pack("<BB", 0, 0) + struct.pack("<dd", 0.003, 0.01)
    p += struct.pack("<dddd", 525, 525, 319.5, 239.5) + struct.pack("<ii", 640, 480)
    p += struct.pack("<d", 19.5) + struct.pack("<I", 1)           # realised step, one model
    p += struct.pack("<I", 3) + b"tri"
    p += struct.pack("<I", 3) + struct.pack("<9f", 0, 0, 0, 0.01, 0, 0, 0, 0.01, 0)
    p += struct.pack("<I", 1) + struct.pack("<3i", 0, 1, 2)
    p += struct.pack("<d", 1e-6) + struct.pack("<3d", 0, 0, 0) + struct.pack("<9d", *([0.0] * 9))
    p += struct.pack("<I", 1) + struct.pack("<3d", 0, 0, 1)      # one stable pose
    p += struct.pack("<12d", 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0) + struct.pack("<dd", 1.0, 0.0)
    p += struct.pack("<I", 0) + struct.pack("<B", 1) + struct.pack("<3d", 0, 0, 1)
    p += struct.pack("<I", 1)                                     # one view
    p += struct.pack("<12d", 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0.5) + struct.pack("<3f", 0, 0, 0.5)
    p += struct.pack("<I", 1) + struct.pack("<I", 4) + struct.pack("<4f", 0.1, 0.2, 0.3, 0.4)
    p += struct.pack("<I", 0) + struct.pack("<I", 100)
    return p


payload = model_db_payload()
db = b"TPMODELS" + struct.pack("<IQ", 1, len(payload)) + payload + struct.pack("<Q", fnv1a(payload))
put("model_db", "one_model.db", b"\x00" + db)
put("model_db", "one_model_payload", b"\x01" + payload)
put("model_db", "version_2.db", b"\x00" + b"TPMODELS" + struct.pack("<IQ", 2, 0) + b"\x00" * 8)

# --- verifier model and skew estimator (first byte: 0 = model, 1 = skew estimator) ----------
floats = struct.pack("<36f", *[0.01 * i for i in range(36)])
header = {"hog": {"win_width": 16, "win_height": 16, "block": 16, "stride": 8, "cell": 8,
                  "bins": 9, "size": 36},
          "frame": {"width": 640, "height": 480},
          "scaling": {"kind": "uniform", "factor": 1.0},
          "classifiers": [{"part_type": "bracket", "stable_poses": [0], "kernel": "linear",
                           "C": 10.0, "gamma": 0.0, "cv_accuracy": 1.0, "n_train": 4, "n_sv": 2,
                           "labels": [1, 2],
                           "pairs": [{"pos": 1, "neg": 2, "rho": 0.1, "offset": 0}]}],
          "payload_floats": 36, "payload_fnv1a64": "%016x" % fnv1a(floats)}
put("verifier_model", "small.model",
    b"\x00trackpick-verifier 1\n" + json.dumps(header).encode() + b"\n" + floats)
real = data("verifier/grasp_verifier.model", binary=True)
put("verifier_model", "real_header_truncated.model", b"\x00" + real[: real.index(b"\n", 30) + 65])
skew_w = struct.pack("<4f", 0.5, -0.25, 0.125, 1.0)
skew = {"feature_size": 4, "scale": 1.0, "payload_bytes": 16, "fnv1a64": str(fnv1a(skew_w)),
        "regressors": [{"part_type": "hub", "bias": 0.5, "lambda": 1e-4, "n_train": 8,
                        "loo_rmse_deg": 2.0, "loo_max_deg": 5.0, "range_deg": 15.0}]}
put("verifier_model", "small.skew",
    b"\x01trackpick-skew 1\n" + json.dumps(skew).encode() + b"\n" + skew_w)

# --- revision DB (JSON) ---------------------------------------------------------------------
put("revision_db", "two_entries.json", json.dumps({
    "format": "trackpick.revision_db", "version": 1,
    "entries": [{"type": "hub", "stable_pose": 0,
                 "revisions": [{"offset_m": [0.001, -0.002, 0.0], "rotation_wxyz": [1, 0, 0, 0]}]},
                {"type": "bracket", "stable_pose": 1,
                 "revisions": [{"offset_m": [0, 0, 0.003],
                                "rotation_wxyz": [0.9998477, 0, 0, 0.0174524]}]}]}, indent=2))
put("revision_db", "not_unit.json", '{"format":"trackpick.revision_db","version":1,"entries":'
    '[{"type":"hub","stable_pose":0,"revisions":[{"offset_m":[0,0,0],"rotation_wxyz":[2,0,0,0]}]}]}')

# --- OTG rows and fault specs ---------------------------------------------------------------
put("otg_row", "one_dof.csv", "1, 0,0,0, 1,0,0, 1,1,1")
put("otg_row", "two_dof.csv", "2, 0,0.5,0, 1,0,0, 2,3,10, -1,0,0.2, 0.5,0.1,0, 1,1,5")
put("otg_row", "nan_limit.csv", "1, 0,0,0, 1,0,0, nan,1,1")
put("otg_row", "inf_target.csv", "1, 0,0,0, inf,0,0, 1,1,1")
put("otg_row", "huge.csv", "1, -1e300,1e300,0, 1e300,0,0, 1e-300,1e300,1e-300")
put("otg_row", "bad_dof.csv", "2.5, 0,0,0")
put("fault_spec", "all.txt", "drop=0.1,latency=0.05,belt=0.2,extrinsic=0.01/2,seed=7")
put("fault_spec", "none.txt", "none")
put("fault_spec", "bad.txt", "drop=2,,latency=")
# --- binary control log (the control logger's format: header, field table, records, trailer) --
def control_log(records, trailer=True, small=False):
    fields = [("t_ns", 2, 1), ("seq", 3, 1)] + [(n, 1, 7) for n in
              ("q", "qd", "q_cmd", "qd_cmd", "tau_cmd", "tau")] + [("tool_pose", 1, 7),
              ("following_error", 1, 1)] + [(n, 5 if n == "jitter_ns" else 4, 1) for n in
              ("skill_id", "skill_status", "safety_flags", "compute_ns", "jitter_ns", "core_state")]
    if small:
        fields = [("t_ns", 2, 1), ("seq", 3, 1), ("q", 1, 2)]
    table, off = b"", 0
    for name, typ, count in fields:
        table += name.encode().ljust(24, b"\0") + struct.pack("<III", typ, count, off)
        off += count * (4 if typ in (4, 5) else 8)
    size = off
    out = b"TPLOG\0v1" + struct.pack("<IIII", 1, 2 if small else 7, size, len(fields)) + table
    for i in range(records):
        rec = struct.pack("<qQ", i * 1000000, i)
        out += rec + bytes(size - len(rec))
    if trailer:
        out += b"TPLOGEND" + struct.pack("<QQQ", records, 0, 0)
    return out


put("control_log", "three_records.log", control_log(3))
put("control_log", "no_trailer.log", control_log(2, trailer=False))
put("control_log", "other_layout.log", control_log(2, small=True))
put("control_log", "truncated.log", control_log(2)[:-40])
# --- arm streaming datagrams (first byte: 0 = state, 1 = command; arm_stream.hpp) ----------
def arm_state(dof, seq=7, flags=1, modes=0x0F, values=None):
    out = struct.pack("<IHBBB3xIq", 0x53415054, 1, dof, flags, modes, seq, 123456789)
    for j in range(dof):
        out += struct.pack("<3d", *(values or (0.1 * j, -0.01 * j, 2.0 * j)))
    return out


def arm_command(dof, mode=1, seq=8, state_seq=7):
    out = struct.pack("<IHBBII", 0x43415054, 1, dof, mode, seq, state_seq)
    for j in range(dof):
        out += struct.pack("<2d", 0.1 * j, 0.0)
    return out


put("arm_stream", "state_7.bin", b"\x00" + arm_state(7))
put("arm_stream", "state_6_stopped.bin", b"\x00" + arm_state(6, flags=0x02))
put("arm_stream", "state_nan.bin", b"\x00" + arm_state(1, values=(float("nan"), 0, 0)))
put("arm_stream", "state_short.bin", b"\x00" + arm_state(2)[:-3])
put("arm_stream", "command_7.bin", b"\x01" + arm_command(7))
put("arm_stream", "command_stop.bin", b"\x01" + arm_command(3, mode=0))
put("arm_stream", "command_bad_mode.bin", b"\x01" + arm_command(1, mode=9))

# --- Modbus TCP replies (first byte: 0 read input, 1 read holding, 2 write multiple, 3-6 the
#     conveyor and Robotiq register maps; for 0-2 the second byte is 0x80 | (count - 1)) -------
def mbap(pdu, tid=1, unit=1):
    return struct.pack(">HHHB", tid, 0, len(pdu) + 1, unit) + pdu


def read_reply(fc, regs):
    return mbap(struct.pack(">BB", fc, 2 * len(regs)) + struct.pack(">%dH" % len(regs), *regs))


put("modbus_reply", "input_5.bin", b"\x00\x84" + read_reply(4, [1, 123, 0xDEAD, 0xBEEF, 7]))
put("modbus_reply", "holding_2.bin", b"\x01\x81" + read_reply(3, [1, 500]))
put("modbus_reply", "input_8_gripper.bin", b"\x00\x87" + read_reply(4, [0x3900, 0, 0x00FF, 0,
                                                                        0, 0, 0, 0]))
put("modbus_reply", "write_2.bin", b"\x02\x81" + mbap(struct.pack(">BHH", 16, 0, 2)))
put("modbus_reply", "exception.bin", b"\x00\x84" + mbap(struct.pack(">BB", 0x84, 2)))
put("modbus_reply", "one_register_short.bin", b"\x00\x84" + read_reply(4, [1, 2, 3, 4]))
put("modbus_reply", "wrong_tid.bin", b"\x00\x04" + read_reply(4, [1, 2, 3, 4, 5])[:7] +
    struct.pack(">BB", 4, 10) + bytes(10))
put("modbus_reply", "conveyor_reply.bin", b"\x03" + struct.pack(">HHIH", 5, 120, 0xDEADBEEF, 3))
put("modbus_reply", "conveyor_request.bin", b"\x04" + struct.pack(">HH", 1, 250))
put("modbus_reply", "robotiq_status.bin",
    b"\x05" + bytes([0x39, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00]) + bytes(8))
put("modbus_reply", "robotiq_request.bin", b"\x06" + bytes([0x09, 0, 0, 0x80, 0xFF, 0x40]) +
    bytes(10))

# --- MCAP recordings (first byte: 0 = read_mcap, 1 = the bytes as a control log to convert) --
MCAP_MAGIC = b"\x89MCAP0\r\n"


def mcap_record(op, content):
    return struct.pack("<BQ", op, len(content)) + content


def mcap_str(t):
    b = t.encode()
    return struct.pack("<I", len(b)) + b


def mcap_file(chunked, statistics=True):
    schema = mcap_record(0x03, struct.pack("<H", 1) + mcap_str("trackpick.Status") +
                         mcap_str("jsonschema") + mcap_str('{"type":"object"}'))
    channel = mcap_record(0x04, struct.pack("<HH", 1, 1) + mcap_str("/status") + mcap_str("json") +
                          struct.pack("<I", 0))
    msgs = [mcap_record(0x05, struct.pack("<HIQQ", 1, i, 1000 * i, 1000 * i) +
                        b'{"state":%d}' % i) for i in range(3)]
    out = MCAP_MAGIC + mcap_record(0x01, mcap_str("") + mcap_str("trackpick seeds"))
    if chunked:
        inner = schema + channel
        offsets = []
        for m in msgs:
            offsets.append(len(inner))
            inner += m
        out += mcap_record(0x06, struct.pack("<QQQI", 0, 2000, len(inner), 0) + mcap_str("") +
                           struct.pack("<Q", len(inner)) + inner)
        index = b"".join(struct.pack("<QQ", 1000 * i, o) for i, o in enumerate(offsets))
        out += mcap_record(0x07, struct.pack("<HI", 1, len(index)) + index)
    else:
        out += schema + channel + b"".join(msgs)
    out += mcap_record(0x0F, struct.pack("<I", 0))
    summary_start = len(out)
    if statistics:
        out += mcap_record(0x0B, struct.pack("<QHIIIIQQI", 3, 1, 1, 0, 0, 1 if chunked else 0, 0,
                                             2000, 10) + struct.pack("<HQ", 1, 3))
    else:
        summary_start = 0
    out += mcap_record(0x02, struct.pack("<QQI", summary_start, 0, 0))
    return out + MCAP_MAGIC


put("mcap", "chunked.mcap", b"\x00" + mcap_file(True))
put("mcap", "unchunked.mcap", b"\x00" + mcap_file(False, statistics=False))
put("mcap", "truncated.mcap", b"\x00" + mcap_file(True)[:-20])
put("mcap", "control_log_three_records.tplog", b"\x01" + control_log(3))
put("mcap", "control_log_other_layout.tplog", b"\x01" + control_log(2, small=True))

# --- the cell layer's text readers ----------------------------------------------------------
put("teach_script", "teach_example.yaml", data("control/teach_example.yaml"))
put("teach_script", "too_hard.yaml", "mode: translation\nsteps:\n  - {push: [300, 0, 0], for_s: 1}\n")
put("teach_script", "record_no_name.yaml", "steps:\n  - {record: }\n  - {wait_s: .nan}\n")
put("sequence_config", "cell.yaml", data("cell.yaml"))
put("sequence_config", "bad_platform.yaml",
    "sequence:\n  initial_q_deg: [0, 10, 0, -90, 0, 80, 0]\n  place:\n"
    "    - {type: hub, platform: nowhere, xy_m: [0, 0]}\n")
EXTRINSICS = ("%YAML:1.0\n---\ncamera: {cam}\nparent: {parent}\nT_{parent}_camera: !!opencv-matrix\n"
              "   rows: 4\n   cols: 4\n   dt: d\n   data: [ 1., 0., 0., 0.01, 0., 1., 0., 0., 0., 0., "
              "1., 0.02,\n       0., 0., 0., 1. ]\nrms_px: 0.3\nviews: 12\n")
put("camera_extrinsics", "kinect.yaml", "\x00" + EXTRINSICS.format(cam="kinect", parent="base"))
put("camera_extrinsics", "webcam.yaml", "\x01" + EXTRINSICS.format(cam="webcam", parent="flange"))
put("camera_extrinsics", "wrong_parent.yaml",
    "\x00" + EXTRINSICS.format(cam="kinect", parent="flange"))
print("seeds written under", CORPUS)
