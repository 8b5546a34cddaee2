"""hsl.render: the numpy software renderer behind render_mode="rgb_array"."""

import numpy as np
import pytest

import hsl
from hsl.render import Renderer, collision_boxes


def robot_mask(renderer, sim):
    """Pixels where the robot is drawn: those that differ from the same view without it."""
    img = renderer.render(sim)
    empty = Renderer(renderer.width, renderer.height, track=renderer.track)
    empty._boxes = []
    background = empty.render(sim)
    return img, np.any(img != background, axis=-1)


def test_image_shape_and_the_robot_where_its_chest_projects():
    sim = hsl.Sim(noise=False)
    sim.step(200)
    r = Renderer(200, 150, track=False, target=(0.0, 0.0, 0.3))
    img, mask = robot_mask(r, sim)
    assert img.shape == (150, 200, 3) and img.dtype == np.uint8
    assert len(collision_boxes()) == 21  # one box per link of the built-in robot
    # the robot covers a plausible part of the image (0.6 m tall at 1.4 m: about half the height)
    rows = np.nonzero(mask.any(axis=1))[0]
    assert 0.35 * 150 < rows.max() - rows.min() < 0.8 * 150
    # its projected chest lies on the robot's pixels, and near the middle of them
    chest = sim.frame_pose("chest")[:3, 3]
    u, v, depth = r.project(chest)[0]
    assert 1.0 < depth < 2.0
    assert mask[int(v), int(u)]
    cols = np.nonzero(mask.any(axis=0))[0]
    assert cols.min() < u < cols.max() and rows.min() < v < rows.max()
    # the lowest robot pixels are the feet boxes' lowest projected corners (within a pixel or two)
    corners = []
    for link, link_from_box, half, _ in collision_boxes():
        if link.endswith("_foot"):
            w = sim.frame_pose(link) @ link_from_box
            for c in np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).T.reshape(-1, 3):
                corners.append(w[:3, :3] @ (c * half) + w[:3, 3])
    lowest = r.project(np.array(corners))[:, 1].max()
    assert abs(lowest - (rows.max() + 0.5)) < 2.0, (lowest, rows.max())


def test_the_image_follows_the_robot():
    sim = hsl.Sim(noise=False)
    sim.step(100)
    r = Renderer(160, 120, track=False)
    a, mask_a = robot_mask(r, sim)
    p = sim.base_position
    sim.set_base_pose(p + [0.0, 0.25, 0.0])  # 25 cm to its left
    b, mask_b = robot_mask(r, sim)
    assert not np.array_equal(a, b)
    shift = np.nonzero(mask_b)[1].mean() - np.nonzero(mask_a)[1].mean()
    expected = r.project(p + [0.0, 0.25, 0.0])[0][0] - r.project(p)[0][0]
    assert abs(expected) > 10 and abs(shift - expected) < 0.25 * abs(expected), (shift, expected)
    # a tracking camera keeps it in place: the robot's pixels hardly move, the floor does
    t = Renderer(160, 120, track=True)
    sim2 = hsl.Sim(noise=False)
    sim2.step(100)
    _, m1 = robot_mask(t, sim2)
    sim2.set_base_pose(sim2.base_position + [0.0, 0.25, 0.0])
    _, m2 = robot_mask(t, sim2)
    assert abs(np.nonzero(m1)[1].mean() - np.nonzero(m2)[1].mean()) < 2


def test_bad_camera_arguments():
    with pytest.raises(ValueError, match="width"):
        Renderer(4, 4)
    with pytest.raises(ValueError, match="direction"):
        Renderer(direction=(0, 0, 1))
    with pytest.raises(ValueError, match="distance"):
        Renderer(distance=-1)
