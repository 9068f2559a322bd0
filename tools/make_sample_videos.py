# SPDX-License-Identifier: Apache-2.0
"""Writes the sample videos of data/samples/: a top-down table scene in which a two-link robot arm reaches a
red block and carries it to a green goal marker.

  reference.mp4         the successful demonstration
  rollout_success.mp4   the same task from a jittered start, at another pace, under slightly different light
  rollout_failure.mp4   reaches and grasps the block, then stalls half way to the goal

Seeded and deterministic. Run with /usr/bin/python3 (needs cv2 and numpy):

  /usr/bin/python3 tools/make_sample_videos.py [--out data/samples]
"""
import argparse
import dataclasses
import math
import pathlib

import cv2
import numpy as np

WIDTH, HEIGHT, FPS = 160, 120, 15
BASE = np.array([28.0, 96.0])       # shoulder of the arm, in pixels
LINK_LENGTHS = (58.0, 50.0)
HOME = np.array([64.0, 30.0])       # gripper position at rest
BLOCK_START = np.array([78.0, 86.0])
GOAL = np.array([128.0, 36.0])
BLOCK_SIZE = 14

# Colours are BGR, as OpenCV draws them.
TABLE = (196, 208, 214)
TABLE_LINES = (184, 196, 203)
BLOCK = (40, 40, 200)
GOAL_COLOUR = (60, 160, 60)
LINK = (120, 96, 72)
JOINT = (60, 60, 60)


@dataclasses.dataclass
class Look:
    """How a video is rendered: a global colour gain and offset, and the block's colour."""
    gain: tuple = (1.0, 1.0, 1.0)
    offset: float = 0.0
    block: tuple = BLOCK


def smoothstep(u):
    u = min(max(u, 0.0), 1.0)
    return u * u * (3 - 2 * u)


def move(start, end, frames):
    """Gripper positions easing from start to end over `frames` frames (end included)."""
    return [start + (end - start) * smoothstep((i + 1) / frames) for i in range(frames)]


def inverse_kinematics(target):
    """Shoulder and elbow angles that put the gripper at `target` (elbow raised, away from the near edge)."""
    l1, l2 = LINK_LENGTHS
    d = target - BASE
    r = min(np.hypot(*d), l1 + l2 - 1e-3)
    cos_elbow = (r * r - l1 * l1 - l2 * l2) / (2 * l1 * l2)
    elbow = math.acos(max(-1.0, min(1.0, cos_elbow)))
    shoulder = math.atan2(d[1], d[0]) - math.atan2(l2 * math.sin(elbow), l1 + l2 * math.cos(elbow))
    return shoulder, elbow


def draw_table(image):
    image[:] = TABLE
    for x in range(0, WIDTH, 20):
        cv2.line(image, (x, 0), (x, HEIGHT), TABLE_LINES, 1)
    for y in range(0, HEIGHT, 20):
        cv2.line(image, (0, y), (WIDTH, y), TABLE_LINES, 1)
    goal = tuple(int(v) for v in GOAL)
    cv2.circle(image, goal, 11, GOAL_COLOUR, 2, cv2.LINE_AA)
    cv2.drawMarker(image, goal, GOAL_COLOUR, cv2.MARKER_CROSS, 8, 1, cv2.LINE_AA)


def draw_block(image, centre, colour):
    half = BLOCK_SIZE / 2
    corners = np.array([[centre[0] - half, centre[1] - half], [centre[0] + half, centre[1] + half]])
    top_left, bottom_right = (tuple(int(round(v)) for v in c) for c in corners)
    cv2.rectangle(image, top_left, bottom_right, colour, cv2.FILLED, cv2.LINE_AA)
    cv2.rectangle(image, top_left, bottom_right, (20, 20, 90), 1, cv2.LINE_AA)


def draw_arm(image, gripper, closed):
    shoulder, elbow = inverse_kinematics(gripper)
    l1, l2 = LINK_LENGTHS
    elbow_point = BASE + l1 * np.array([math.cos(shoulder), math.sin(shoulder)])
    hand_angle = shoulder + elbow
    hand = elbow_point + l2 * np.array([math.cos(hand_angle), math.sin(hand_angle)])

    def px(p):
        return tuple(int(round(v)) for v in p)

    cv2.circle(image, px(BASE), 10, JOINT, cv2.FILLED, cv2.LINE_AA)
    cv2.line(image, px(BASE), px(elbow_point), LINK, 8, cv2.LINE_AA)
    cv2.line(image, px(elbow_point), px(hand), LINK, 6, cv2.LINE_AA)
    cv2.circle(image, px(elbow_point), 5, JOINT, cv2.FILLED, cv2.LINE_AA)
    # Two fingers across the hand's direction; they close around the block while carrying it.
    across = np.array([-math.sin(hand_angle), math.cos(hand_angle)])
    along = np.array([math.cos(hand_angle), math.sin(hand_angle)])
    spread = (BLOCK_SIZE / 2 + 1) if closed else (BLOCK_SIZE / 2 + 5)
    for side in (-1, 1):
        root = hand + side * spread * across
        cv2.line(image, px(hand), px(root), JOINT, 3, cv2.LINE_AA)
        cv2.line(image, px(root), px(root + 7 * along), JOINT, 3, cv2.LINE_AA)


def render(gripper, block, closed, look):
    image = np.zeros((HEIGHT, WIDTH, 3), np.uint8)
    draw_table(image)
    draw_block(image, block, look.block)
    draw_arm(image, gripper, closed)
    adjusted = image.astype(np.float32) * np.array(look.gain, np.float32) + look.offset
    return np.clip(adjusted, 0, 255).astype(np.uint8)


def episode(home, block_start, reach, carry, settle, pause=0, stall_at=None, rng=None):
    """(gripper, block, closed) per frame: pause, reach the block, carry it to the goal (or stop at the
    fraction `stall_at` of the way and tremble there), then move back up a little."""
    frames = [(home, block_start, False)] * pause
    for g in move(home, block_start, reach):
        frames.append((g, block_start, False))
    end = GOAL if stall_at is None else block_start + stall_at * (GOAL - block_start)
    carry_frames = carry if stall_at is None else max(2, int(carry * stall_at))
    for g in move(block_start, end, carry_frames):
        frames.append((g, g, True))
    if stall_at is None:
        for g in move(GOAL, GOAL + np.array([-22.0, -4.0]), settle):
            frames.append((g, GOAL, False))
    else:
        # The arm keeps its grip but gets stuck: small tremors, no progress, for the rest of the episode.
        for _ in range(settle + carry - carry_frames):
            g = end + rng.normal(0.0, 0.8, 2)
            frames.append((g, g, True))
    return frames


def write_video(path, frames, look):
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), FPS, (WIDTH, HEIGHT))
    if not writer.isOpened():
        raise RuntimeError(f"cannot open a mp4v writer for {path}")
    for gripper, block, closed in frames:
        writer.write(render(gripper, block, closed, look))
    writer.release()
    check_video(path, len(frames))


def check_video(path, expected_frames):
    """Reads the video back as the C++ side will (OpenCV's VideoCapture) and checks its frame count."""
    capture = cv2.VideoCapture(str(path))
    count = 0
    while True:
        ok, frame = capture.read()
        if not ok:
            break
        if frame.shape != (HEIGHT, WIDTH, 3):
            raise RuntimeError(f"{path}: frame {count} has shape {frame.shape}")
        count += 1
    capture.release()
    if count != expected_frames:
        raise RuntimeError(f"{path}: read back {count} frames, wrote {expected_frames}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=pathlib.Path,
                        default=pathlib.Path(__file__).resolve().parents[1] / "data" / "samples")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(2024)

    videos = {
        "reference.mp4": (episode(HOME, BLOCK_START, reach=24, carry=36, settle=12), Look()),
        "rollout_success.mp4": (
            episode(HOME + rng.normal(0, 4, 2), BLOCK_START + rng.normal(0, 2, 2), reach=30, carry=44,
                    settle=10, pause=5),
            Look(gain=(1.0, 1.0, 0.97), offset=5.0, block=(40, 70, 215))),
        "rollout_failure.mp4": (
            episode(HOME + rng.normal(0, 4, 2), BLOCK_START + rng.normal(0, 2, 2), reach=26, carry=40,
                    settle=16, stall_at=0.45, rng=rng),
            Look(gain=(0.97, 1.0, 1.03), offset=-4.0)),
    }
    for name, (frames, look) in videos.items():
        write_video(args.out / name, frames, look)
        print(f"{args.out / name}: {len(frames)} frames, {(args.out / name).stat().st_size} bytes")


if __name__ == "__main__":
    main()
