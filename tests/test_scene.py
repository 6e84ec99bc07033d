"""hullnav.scene: targets from meshes, the shipped targets, ray-cast visibility and illumination.

The ray cast (NumPy Möller–Trumbore) is checked against trimesh's own intersector on every
keypoint of 60 random poses of each non-convex target; face-normal culling alone is shown wrong
there; shadows are checked on a case built by hand (the Tango panel shading the bus's +y side).
"""

from __future__ import annotations

import os

import numpy as np
import pytest

trimesh = pytest.importorskip("trimesh", reason="hullnav.scene needs trimesh (pip install 'hullnav[render]')")

import hullnav  # noqa: E402
from hullnav import InvalidInputError  # noqa: E402
from hullnav.scene import (  # noqa: E402
    Target,
    backface_visible,
    boomsat,
    sharp_corners,
    speedplus_camera,
    tango,
    tango_keypoints,
    visibility,
)
from hullnav.scene import target as target_mod  # noqa: E402
from hullnav.scene.raycast import point_triangle_distance, ray_hits  # noqa: E402

# tango3Dpoints of tpark94/speedplusbaseline src/utils/tangoPoints.mat (3 x 11), as printed by scipy.io.loadmat
TANGO_MAT = np.array(
    [
        [-0.37, -0.37, 0.37, 0.37, -0.37, -0.37, 0.37, 0.37, -0.5427, 0.5427, 0.305],
        [-0.385, 0.385, 0.385, -0.385, -0.264, 0.304, 0.304, -0.264, 0.4877, 0.4877, -0.579],
        [0.3215, 0.3215, 0.3215, 0.3215, 0.0, 0.0, 0.0, 0.0, 0.2535, 0.2591, 0.2515],
    ]
)

CAM = speedplus_camera(scale=1 / 6)  # 320 x 200, the SPEED+ field of view and distortion


def random_poses(n, seed, rmin, rmax, camera=CAM):
    """Random attitudes, the target origin inside the (pinhole) field of view at rmin..rmax."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        q = rng.standard_normal(4)
        q /= np.linalg.norm(q)
        u = rng.uniform(0.2, 0.8) * camera.width
        v = rng.uniform(0.2, 0.8) * camera.height
        d = np.array([(u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy, 1.0])
        pos = d / np.linalg.norm(d) * rng.uniform(rmin, rmax)
        out.append(hullnav.Pose.from_quaternion(pos, q))
    return out


def trimesh_occluded(target, pose):
    """The independent check: trimesh's ray intersector (ray_triangle, no embree)."""
    pytest.importorskip("rtree", reason="trimesh's ray intersector needs rtree (in the test extra)")
    R, t = pose.rotation, pose.position
    c = -R.T @ t
    kp = target.keypoints
    d = kp - c
    dist = np.linalg.norm(d, axis=1)
    inter = trimesh.ray.ray_triangle.RayMeshIntersector(target.mesh)
    loc, iray, _ = inter.intersects_location(np.tile(c, (len(kp), 1)), d / dist[:, None], multiple_hits=True)
    hit_d = np.linalg.norm(loc - c, axis=1)
    occ = np.zeros(len(kp), bool)
    for r, hd in zip(iray, hit_d):
        if hd < dist[r] - target.keypoint_tol[r]:
            occ[r] = True
    return occ


def trimesh_shadowed(target, pose, sun_cam):
    pytest.importorskip("rtree", reason="trimesh's ray intersector needs rtree (in the test extra)")
    s_t = pose.rotation.T @ (np.asarray(sun_cam) / np.linalg.norm(sun_cam))
    kp = target.keypoints
    inter = trimesh.ray.ray_triangle.RayMeshIntersector(target.mesh)
    origins = kp + s_t * target.keypoint_tol[:, None]
    return inter.intersects_any(origins, np.tile(s_t, (len(kp), 1)))


# ------------------------------------------------------------------ the shipped targets


def test_tango_keypoints_are_the_speedplus_numbers():
    kp = tango_keypoints()
    np.testing.assert_array_equal(kp, TANGO_MAT.T)
    t = tango()
    np.testing.assert_array_equal(t.keypoints, TANGO_MAT.T)
    # every keypoint is a vertex of our mesh (offset 0) and lies on its faces
    assert t.keypoint_offset.max() < 1e-12
    assert all(len(f) >= 3 for f in t.keypoint_faces)
    assert t.name == "tango" and len(t.triangles) < 200
    # the data ships with its licence and attribution
    data = os.path.join(os.path.dirname(target_mod.__file__), "data")
    lic = open(os.path.join(data, "LICENSE-speedplusbaseline.md")).read()
    assert "MIT License" in lic and "SLAB Group" in lic
    assert "cc904248bb0b7fd781c1891b07bd3e16aca12e6a" in open(os.path.join(data, "README.md")).read()


def test_boomsat_is_non_convex_with_keypoints_on_the_surface():
    b = boomsat()
    assert b.n_keypoints == 18 and b.keypoint_offset.max() < 1e-9
    # far from convex: the dish overhangs the bus top, wings and boom stick out
    assert b.mesh.convex_hull.volume > 2.0 * 1.0  # bus 1 m^3 is most of the solid volume


def test_targets_are_cached_and_read_only():
    assert tango() is tango()
    with pytest.raises(ValueError):
        tango().keypoints[0, 0] = 1.0
    with pytest.raises(TypeError):
        Target()


def test_speedplus_camera_numbers():
    cam = speedplus_camera()
    assert (cam.width, cam.height) == (1920, 1200)
    assert cam.fx == pytest.approx(2988.5795163815555) and cam.fy == pytest.approx(2988.3401159176124)
    assert (cam.cx, cam.cy) == (960.0, 600.0)
    np.testing.assert_allclose(
        np.asarray(cam.distortion)[:5],
        [
            -0.22383016606510672,
            0.51409797089106379,
            -0.00066499611998340662,
            -0.00021404771667484594,
            -0.13124227429077406,
        ],
    )
    assert speedplus_camera(distortion=False).is_pinhole
    small = speedplus_camera(scale=0.5)
    assert (small.width, small.height) == (960, 600) and small.fx == pytest.approx(2988.5795163815555 / 2)
    with pytest.raises(InvalidInputError):
        speedplus_camera(scale=0)


# ------------------------------------------------------------------ ray casting


def test_ray_hits_matches_a_hand_case():
    tri = np.array([[[0.0, 0, 1], [1, 0, 1], [0, 1, 1]]])
    t = ray_hits(np.zeros((3, 3)), np.array([[0.2, 0.2, 1.0], [0.9, 0.9, 1.0], [1.0, 0.0, 0.0]]), tri)
    assert t[0, 0] == pytest.approx(1.0) and np.isinf(t[1, 0]) and np.isinf(t[2, 0])
    d = point_triangle_distance(np.array([[0.2, 0.2, 3.0], [2.0, 0.0, 1.0], [-1.0, -1.0, 1.0]]), tri)
    np.testing.assert_allclose(d[:, 0], [2.0, 1.0, np.sqrt(2.0)])


@pytest.mark.parametrize("make", [tango, boomsat], ids=["tango", "boomsat"])
def test_occlusion_matches_trimesh_on_every_keypoint_of_60_poses(make):
    target = make()
    rmin, rmax = (3.0, 12.0) if target.name == "tango" else (8.0, 30.0)
    poses = random_poses(60, seed=23, rmin=rmin, rmax=rmax)
    n_occ = n_vis = 0
    for pose in poses:
        vis = visibility(CAM, pose, target)
        ref = trimesh_occluded(target, pose)
        np.testing.assert_array_equal(vis.occluded, ref)
        n_occ += int(vis.occluded.sum())
        n_vis += int((~vis.occluded).sum())
    # not a trivial agreement: both outcomes are frequent
    assert n_occ > 60 and n_vis > 60


@pytest.mark.parametrize("make", [tango, boomsat], ids=["tango", "boomsat"])
def test_shadows_match_trimesh(make):
    target = make()
    rng = np.random.default_rng(5)
    n_sh = 0
    for pose in random_poses(50, seed=7, rmin=5.0, rmax=15.0):
        sun = rng.standard_normal(3)
        vis = visibility(CAM, pose, target, sun)
        ref = trimesh_shadowed(target, pose, sun)
        np.testing.assert_array_equal(vis.shadowed, ref)
        n_sh += int(vis.shadowed.sum())
        assert np.array_equal(vis.lit, ~vis.shadowed & vis.sun_facing)
    assert n_sh > 30


@pytest.mark.parametrize("make", [tango, boomsat], ids=["tango", "boomsat"])
def test_backface_culling_alone_is_wrong_on_a_non_convex_target(make):
    """Face-normal culling calls keypoints visible that a panel, dish or boom hides."""
    target = make()
    wrong = 0
    for pose in random_poses(60, seed=23, rmin=5.0, rmax=30.0):
        vis = visibility(CAM, pose, target)
        cull = backface_visible(CAM, pose, target)
        wrong += int((cull & vis.occluded).sum())
        # a keypoint ray casting sees is one culling sees too (it only misses occluders)
        assert not (vis.visible & ~cull).any()
    assert wrong >= 5


def _pose_looking_at(target_dir_t, distance):
    """Camera looking at the target origin from direction target_dir_t (target frame)."""
    z = -np.asarray(target_dir_t, float)
    z /= np.linalg.norm(z)
    x = np.cross([0.0, 0.0, 1.0], z) if abs(z[2]) < 0.9 else np.cross([0.0, 1.0, 0.0], z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    Rct = np.stack([x, y, z])  # rows: camera axes in the target frame -> R target->camera
    return hullnav.Pose.from_matrix(np.array([0.0, 0.0, distance]), Rct)


def test_panel_shades_the_bus_corners_under_its_overhang():
    """Sun high over +y: the panel's 8.1 cm overhang shades bottom corners 5 and 6 (y = 0.304)."""
    t = tango()
    pose = _pose_looking_at([0.3, 1.0, 0.6], 6.0)  # camera on the +y side, above
    R = pose.rotation
    s_t = np.array([0.0, 0.2, 1.0])
    v = visibility(CAM, pose, t, R @ s_t)
    assert v.sun_facing[[5, 6]].all()  # the bus's +y face is turned to the Sun ...
    assert v.shadowed[[5, 6]].all() and not v.lit[[5, 6]].any()  # ... but the panel shades it
    assert v.lit[[0, 1, 2, 3]].all()  # panel top corners in the Sun
    assert not v.lit[[4, 7]].any()  # the -y bottom corners: their faces are turned away
    # a lower Sun from +y clears the overhang: the same corners are lit
    v2 = visibility(CAM, pose, t, R @ np.array([0.0, 1.0, 0.5]))
    assert v2.lit[[5, 6]].all()
    # the Sun below: the panel top corners are on faces turned away
    v3 = visibility(CAM, pose, t, R @ np.array([0.0, 0.0, -1.0]))
    assert not v3.lit[[0, 1, 2, 3]].any() and v3.lit[[4, 5, 6, 7]].all()


def test_panel_hides_the_bottom_corners_from_above():
    t = tango()
    pose = _pose_looking_at([0.0, 0.0, 1.0], 8.0)  # straight down onto the panel
    v = visibility(CAM, pose, t)
    assert v.in_fov.all()
    assert v.visible[[0, 1, 2, 3]].all() and v.occluded[[4, 5, 6, 7]].all()
    # from straight below: the bottom corners are seen, the panel's top corners are behind the panel
    vb = visibility(CAM, _pose_looking_at([0.0, 0.0, -1.0], 8.0), t)
    assert vb.visible[[4, 5, 6, 7]].all() and vb.occluded[[0, 1, 2, 3]].all()


def test_in_fov_uses_the_camera_model():
    t = tango()
    pose = hullnav.Pose.from_euler([0.0, 0.0, 5.0], [0.0, 0.0, 0.0], degrees=True)
    v = visibility(CAM, pose, t)
    np.testing.assert_array_equal(v.in_fov, hullnav.project(CAM, pose, t.keypoints).visible)
    behind = hullnav.Pose.from_euler([0.0, 0.0, -5.0], [0.0, 0.0, 0.0], degrees=True)
    assert not visibility(CAM, behind, t).in_fov.any()


# ------------------------------------------------------------------ meshes from files, corners


def test_corners_of_a_box_and_of_tango():
    box = trimesh.creation.box(extents=[1.0, 2.0, 3.0])
    tgt = Target.from_mesh(box, corners=True, name="box")
    assert tgt.n_keypoints == 8
    np.testing.assert_allclose(np.sort(np.abs(tgt.keypoints), axis=0), np.tile([0.5, 1.0, 1.5], (8, 1)))
    c = sharp_corners(tango().mesh)
    kp = tango().keypoints
    d = np.linalg.norm(kp[:, None] - c[None], axis=2).min(axis=1)
    assert (d < 1e-9).all()  # every Tango keypoint is a sharp convex corner of our mesh
    sphere = trimesh.creation.icosphere(subdivisions=3)
    with pytest.raises(InvalidInputError, match="no sharp convex corner"):
        Target.from_mesh(sphere, corners=True)


@pytest.mark.parametrize("ext", ["obj", "stl", "ply", "glb", "off"])
def test_from_mesh_reads_files(tmp_path, ext):
    t = tango()
    p = tmp_path / f"tango.{ext}"
    t.mesh.export(p)
    t2 = Target.from_mesh(p, t.keypoints)
    assert t2.name == "tango" and len(t2.triangles) == len(t.triangles)
    assert t2.keypoint_offset.max() < 1e-6
    pose = random_poses(1, seed=1, rmin=4, rmax=4)[0]
    np.testing.assert_array_equal(visibility(CAM, pose, t2).occluded, visibility(CAM, pose, t).occluded)


def test_face_colours_become_albedo():
    box = trimesh.creation.box()
    box.visual.face_colors = np.tile([255, 255, 255, 255], (12, 1))
    box.visual.face_colors[:2] = [0, 0, 0, 255]
    t = Target.from_mesh(box, corners=True)
    assert t.albedo[0] == 0.0 and t.albedo[5] == pytest.approx(1.0)


# ------------------------------------------------------------------ hostile input


def test_hostile_paths(tmp_path):
    with pytest.raises(InvalidInputError, match="is a directory"):
        Target.from_mesh(tmp_path, np.zeros((1, 3)))
    if os.path.exists("/dev/zero"):
        with pytest.raises(InvalidInputError, match="not a regular file"):
            Target.from_mesh("/dev/zero", np.zeros((1, 3)))
    with pytest.raises(InvalidInputError, match="cannot stat"):
        Target.from_mesh(tmp_path / "missing.obj", np.zeros((1, 3)))
    empty = tmp_path / "empty.obj"
    empty.write_bytes(b"")
    with pytest.raises(InvalidInputError, match="is empty"):
        Target.from_mesh(empty, np.zeros((1, 3)))
    huge = tmp_path / "huge.stl"
    with open(huge, "wb") as fh:  # sparse: no disk used
        fh.truncate(target_mod.MAX_FILE_BYTES + 1)
    with pytest.raises(InvalidInputError, match="more than the limit"):
        Target.from_mesh(huge, np.zeros((1, 3)))
    txt = tmp_path / "mesh.txt"
    txt.write_text("v 0 0 0\n")
    with pytest.raises(InvalidInputError, match="extension"):
        Target.from_mesh(txt, np.zeros((1, 3)))
    for name, data in [
        ("garbage.stl", np.random.default_rng(0).bytes(3000)),
        ("garbage.glb", b"glTF" + np.random.default_rng(1).bytes(500)),
        ("noface.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\n"),
        ("nan.obj", b"v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"),
        ("flat.obj", b"v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n"),
        ("badidx.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"),
        ("text.ply", b"this is not a ply file\n"),
    ]:
        p = tmp_path / name
        p.write_bytes(data)
        with pytest.raises(InvalidInputError) as exc:
            Target.from_mesh(p, np.zeros((1, 3)))
        assert name in str(exc.value) or "mesh" in str(exc.value)


def test_hostile_meshes_and_keypoints():
    box = trimesh.creation.box()
    kp = np.array(box.vertices[:3])
    with pytest.raises(InvalidInputError, match="file path or a trimesh"):
        Target.from_mesh(42, kp)
    bad = box.copy()
    bad.vertices = np.where(np.arange(8)[:, None] == 0, np.nan, bad.vertices)
    with pytest.raises(InvalidInputError, match="non-finite"):
        Target.from_mesh(bad, kp)
    with pytest.raises(InvalidInputError, match="no triangle faces"):
        Target.from_mesh(trimesh.Trimesh(vertices=np.eye(3), faces=np.zeros((0, 3), int)), kp)
    big = box.copy()
    big.vertices = big.vertices * 1e6
    with pytest.raises(InvalidInputError, match="units"):
        Target.from_mesh(big, kp)
    tiny = box.copy()
    tiny.vertices = tiny.vertices * 1e-5
    with pytest.raises(InvalidInputError, match="diagonal"):
        Target.from_mesh(tiny, kp * 1e-5)
    for bad_kp, msg in [
        (np.zeros((3, 2)), r"\(m, 3\)"),
        (np.zeros(3), r"\(m, 3\)"),
        (np.zeros((0, 3)), "need 1 to"),
        ([[0.5, 0.5, np.nan]], "non-finite"),
        ([["a", "b", "c"]], "numeric"),
        ([[5.0, 0.0, 0.0]], "from the surface"),
    ]:
        with pytest.raises(InvalidInputError, match=msg):
            Target.from_mesh(box, bad_kp)
    with pytest.raises(InvalidInputError, match="not both"):
        Target.from_mesh(box, kp, corners=True)
    with pytest.raises(InvalidInputError, match="no keypoints"):
        Target.from_mesh(box)
    with pytest.raises(InvalidInputError, match="albedo"):
        Target.from_mesh(box, kp, albedo=np.ones(5))
    with pytest.raises(InvalidInputError, match="specular"):
        Target.from_mesh(box, kp, specular=2.0)
    # max_offset: a keypoint inside the box at 0.1 m accepted when allowed, its tolerance grows
    t = Target.from_mesh(box, [[0.0, 0.0, 0.4]], max_offset=np.inf)
    assert t.keypoint_offset[0] == pytest.approx(0.1) and t.keypoint_tol[0] > 0.1


def test_hostile_visibility_arguments():
    t = tango()
    pose = hullnav.Pose.from_euler([0.0, 0.0, 5.0], [0.0, 0.0, 0.0], degrees=True)
    for sun, msg in [((0, 0, 0), "zero vector"), ((np.nan, 0, 1), "finite"), ((1, 2), "3-vector"), ("up", "3-vector")]:
        with pytest.raises(InvalidInputError, match=msg):
            visibility(CAM, pose, t, sun)
    with pytest.raises(InvalidInputError, match="Target"):
        visibility(CAM, pose, "tango")
    with pytest.raises(InvalidInputError, match="Pose"):
        visibility(CAM, np.eye(4), t)
    with pytest.raises(InvalidInputError, match="Camera"):
        visibility(None, pose, t)
    with pytest.raises(InvalidInputError, match="image size"):
        visibility(hullnav.Camera(1000.0), pose, t)
