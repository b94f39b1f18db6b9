"""BlazePose's 33 landmarks and the 13 joints both its skeleton and the Brown body model define.

Shared by the detector (swarmtrack.pose_detector), the triangulation's left/right repair
(swarmtrack.triangulation) and the peer's comparison with our poses (swarmtrack.keypoints).
"""
# BlazePose's 33 landmarks (the person's own left and right).
LANDMARK_NAMES = (
    "nose", "left_eye_inner", "left_eye", "left_eye_outer", "right_eye_inner", "right_eye", "right_eye_outer",
    "left_ear", "right_ear", "mouth_left", "mouth_right", "left_shoulder", "right_shoulder", "left_elbow",
    "right_elbow", "left_wrist", "right_wrist", "left_pinky", "right_pinky", "left_index", "right_index",
    "left_thumb", "right_thumb", "left_hip", "right_hip", "left_knee", "right_knee", "left_ankle",
    "right_ankle", "left_heel", "right_heel", "left_foot_index", "right_foot_index")
N_LANDMARKS = 33
# Joints both skeletons define: name -> (BlazePose landmarks averaged, our joint centres with weights).
# "head": the ears' midpoint against the point 70% of the way from our neck to our head top. The model's
# head cone starts at the shoulder line, so its middle is at the jaw; the ears sit higher (on the demo
# 159 mm above the torso top of a 230 mm head, i.e. 0.69).
HEAD_EARS = 0.7
PEER_JOINTS = {
    "left_hip": ((23,), {"left_hip": 1.0}), "right_hip": ((24,), {"right_hip": 1.0}),
    "left_knee": ((25,), {"left_knee": 1.0}), "right_knee": ((26,), {"right_knee": 1.0}),
    "left_ankle": ((27,), {"left_ankle": 1.0}), "right_ankle": ((28,), {"right_ankle": 1.0}),
    "left_shoulder": ((11,), {"left_shoulder": 1.0}), "right_shoulder": ((12,), {"right_shoulder": 1.0}),
    "left_elbow": ((13,), {"left_elbow": 1.0}), "right_elbow": ((14,), {"right_elbow": 1.0}),
    "left_wrist": ((15,), {"left_wrist": 1.0}), "right_wrist": ((16,), {"right_wrist": 1.0}),
    "head": ((7, 8), {"neck": 1.0 - HEAD_EARS, "head_top": HEAD_EARS}),
}
PEER_JOINT_NAMES = tuple(PEER_JOINTS)
