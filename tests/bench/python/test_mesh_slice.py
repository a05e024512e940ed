"""usvs.load_mesh, usvs.mesh_from_arrays, usvs.slice: areas in closed form, L against a finite
difference of the features, and the errors bad input raises."""
import math
import os
import unittest

import numpy as np

import usvs

SOURCE = os.environ.get("USVS_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", "..", ".."))


def box_mesh(wx, wy, wz):
    """An axis-aligned box centred on the origin, 12 faces counter-clockwise seen from outside."""
    v = np.array([[x, y, z] for x in (-wx / 2, wx / 2) for y in (-wy / 2, wy / 2) for z in (-wz / 2, wz / 2)])
    # vertex index = 4 * ix + 2 * iy + iz
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    faces = []
    for a, b, c, d in quads:
        faces += [(a, b, c), (a, c, d)]
    return usvs.mesh_from_arrays(v, np.array(faces), name="box")


def pose_times_twist(pose, twist):
    """The six numbers of X * exp([twist]) for a small body twist (rotation by Rodrigues)."""
    def rot(r):
        th = np.linalg.norm(r)
        if th < 1e-15:
            return np.eye(3)
        k = r / th
        K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        return np.eye(3) + math.sin(th) * K + (1 - math.cos(th)) * K @ K
    X = np.eye(4)
    X[:3, :3] = rot(np.asarray(pose[3:]))
    X[:3, 3] = pose[:3]
    # exp of a twist (v, w) to second order is enough for the central difference below only if exact:
    # use the closed form of SE(3).
    v, w = np.asarray(twist[:3]), np.asarray(twist[3:])
    th = np.linalg.norm(w)
    E = np.eye(4)
    E[:3, :3] = rot(w)
    if th < 1e-15:
        E[:3, 3] = v
    else:
        W = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
        V = np.eye(3) + (1 - math.cos(th)) / th**2 * W + (th - math.sin(th)) / th**3 * W @ W
        E[:3, 3] = V @ v
    return X @ E


class MeshTest(unittest.TestCase):
    def test_box_from_arrays_has_its_volume_and_an_exact_section_area(self):
        box = box_mesh(0.04, 0.03, 0.02)
        self.assertEqual(box.face_count, 12)
        self.assertAlmostEqual(box.volume, 0.04 * 0.03 * 0.02, delta=1e-15)
        # The image plane z = 0 of the identity pose is the box's xy mid-plane: a 4 x 3 cm rectangle.
        cut = usvs.slice(box, [0, 0, 0, 0, 0, 0])
        self.assertAlmostEqual(cut["area"], 0.04 * 0.03, delta=1e-15)
        self.assertAlmostEqual(cut["features"]["xg"], 0.0, delta=1e-15)
        self.assertAlmostEqual(cut["features"]["sqrt_a"], math.sqrt(0.04 * 0.03), delta=1e-15)
        self.assertEqual(len(cut["contours"]), 1)
        self.assertEqual(cut["contours"][0].shape[1], 2)
        self.assertEqual(cut["normals"][0].shape, (cut["contours"][0].shape[0], 3))
        self.assertEqual(cut["interaction_matrix"].shape, (6, 6))
        self.assertEqual(cut["bounds"]["x"], (-0.02, 0.02))
        # Tilted 30 degrees about the image x axis: the rectangle lengthens in y by 1/cos.
        cut = usvs.slice(box, [0, 0, 0, math.radians(30), 0, 0])
        self.assertAlmostEqual(cut["area"], 0.04 * 0.03 / math.cos(math.radians(30)), delta=1e-15)

    def test_sphere_section_area_is_pi_r2_minus_d2(self):
        sphere = usvs.shape("sphere")
        r = sphere.upper[0]
        # Off the icosphere's vertex rings (a plane through vertices takes one side's normals).
        for d in (0.0013, 0.0071, 0.0123):
            cut = usvs.slice(sphere, [0, 0, d, 0, 0, 0])
            self.assertAlmostEqual(cut["area"], math.pi * (r * r - d * d), delta=0.01 * math.pi * r * r)
            # In-plane columns of eq. 40 (exact on facets too): L_xg = [-1 0 0 0 . yg], L_yg = [0 -1 0 . 0 -xg].
            L = cut["interaction_matrix"]
            np.testing.assert_allclose(L[0, [0, 1, 5]], [-1, 0, cut["features"]["yg"]], atol=1e-9)
            np.testing.assert_allclose(L[1, [0, 1, 5]], [0, -1, -cut["features"]["xg"]], atol=1e-9)

    def test_interaction_matrix_equals_a_finite_difference_of_the_features(self):
        # The kidney: no section is centrally symmetric, so phi2 is well conditioned (an ellipsoid's
        # sections are ellipses, whose phi2 is 0 / 0).
        mesh = usvs.shape("kidney")
        pose = np.array([0.002, -0.003, 0.004, 0.2, -0.15, 0.3])
        cut = usvs.slice(mesh, pose)
        L = cut["interaction_matrix"]
        self.assertTrue(np.all(np.isfinite(L)))
        h = 1e-6
        for axis in range(6):
            e = np.zeros(6)
            e[axis] = h
            plus = usvs.slice(mesh, pose_times_twist(pose, e))["s"]
            minus = usvs.slice(mesh, pose_times_twist(pose, -e))["s"]
            fd = (plus - minus) / (2 * h)
            np.testing.assert_allclose(fd, L[:, axis], rtol=1e-4, atol=1e-5 * max(1.0, np.abs(L[:, axis]).max()),
                                       err_msg=f"column {axis}")

    def test_load_mesh_reads_the_bundled_kidney_and_scales_it(self):
        path = os.path.join(SOURCE, "meshes", "kidney.stl")
        kidney = usvs.load_mesh(path)
        half = usvs.load_mesh(path, scale=0.5)
        self.assertAlmostEqual(half.volume, kidney.volume / 8, delta=1e-12)
        self.assertEqual(kidney.vertices.shape[1], 3)
        self.assertEqual(kidney.faces.shape, (kidney.face_count, 3))

    def test_missing_file_raises_file_not_found_naming_it(self):
        with self.assertRaises(FileNotFoundError) as caught:
            usvs.load_mesh("/nonexistent/organ.stl")
        self.assertIn("/nonexistent/organ.stl", str(caught.exception))
        self.assertEqual(caught.exception.field, "file")

    def test_bad_scale_raises_value_error_with_the_project_message(self):
        path = os.path.join(SOURCE, "meshes", "kidney.stl")
        with self.assertRaises(ValueError) as caught:
            usvs.load_mesh(path, scale=-1)
        self.assertIsInstance(caught.exception, usvs.InputError)
        self.assertEqual(str(caught.exception), f"{path}: mesh-scale = -1: expected a finite number > 0")
        self.assertEqual(caught.exception.value, "-1")

    def test_a_plane_missing_the_object_and_bad_poses_are_value_errors(self):
        sphere = usvs.shape("sphere")
        with self.assertRaises(ValueError) as caught:
            usvs.slice(sphere, [0, 0, 0.5, 0, 0, 0])
        self.assertIn("pose", str(caught.exception))
        self.assertIn("misses", str(caught.exception))
        with self.assertRaisesRegex(ValueError, "six numbers"):
            usvs.slice(sphere, [0, 0, 0])
        with self.assertRaisesRegex(ValueError, "finite"):
            usvs.slice(sphere, [0, 0, float("nan"), 0, 0, 0])
        with self.assertRaisesRegex(ValueError, "faces\\[0\\]"):
            usvs.mesh_from_arrays(np.zeros((3, 3)), np.array([[0, 1, 7]]))



class BmodeImageTest(unittest.TestCase):
    POSE = [0, -0.04, 0.003, 0.05, -0.04, 0.02]

    def cli_png(self, *args):
        """The image `usvs slice --bmode` writes for the same mesh, pose and options."""
        import subprocess
        import tempfile
        try:
            import matplotlib.image
        except ImportError:
            self.skipTest("matplotlib (python3-matplotlib) reads the PNG")
        binary = os.path.join(os.path.dirname(usvs.__file__), "..", "..", "usvs")
        if not os.path.exists(binary):
            self.skipTest("the usvs program is not beside the module (an installed module)")
        with tempfile.TemporaryDirectory() as tmp:
            png = os.path.join(tmp, "bmode.png")
            subprocess.run([binary, "slice", "--mesh", os.path.join(SOURCE, "meshes", "kidney.stl"), "--pose",
                            " ".join(map(str, self.POSE)), "--bmode", png, *args], check=True, capture_output=True)
            return np.round(matplotlib.image.imread(png) * 255).astype(np.uint8)

    def test_the_image_is_the_clis_and_follows_seed_frame_and_fields(self):
        mesh = usvs.load_mesh(os.path.join(SOURCE, "meshes", "kidney.stl"))
        image = usvs.bmode_image(mesh, self.POSE, seed=3)
        self.assertEqual(image.dtype, np.uint8)
        self.assertEqual(image.shape, (400, 267))
        np.testing.assert_array_equal(image, self.cli_png("--bmode-seed", "3"))
        convex = usvs.bmode_image(mesh, self.POSE, seed=3, bmode={"array": "convex"})
        np.testing.assert_array_equal(convex, self.cli_png("--bmode-seed", "3", "--bmode-array", "convex"))
        self.assertEqual(convex[0, 0], 0)  # outside the sector: black
        # Another seed is another speckle; another frame only another electronic noise.
        other_seed = usvs.bmode_image(mesh, self.POSE, seed=4)
        other_frame = usvs.bmode_image(mesh, self.POSE, seed=3, frame=1)
        tissue = image > 60
        self.assertGreater(tissue.sum(), 2000)
        seed_change = np.abs(other_seed.astype(int) - image)[tissue].mean()
        frame_change = np.abs(other_frame.astype(int) - image)[tissue].mean()
        self.assertGreater(seed_change, 10 * frame_change)
        self.assertGreater(frame_change, 0)
        with self.assertRaisesRegex(ValueError, "bmode.array"):
            usvs.bmode_image(mesh, self.POSE, bmode={"array": "fan"})
        with self.assertRaisesRegex(ValueError, "finite"):
            usvs.bmode_image(mesh, self.POSE, bmode={"noise_floor": float("nan")})
        # numpy scalars are numbers too.
        np.testing.assert_array_equal(usvs.bmode_image(mesh, self.POSE, seed=3, bmode={"noise_floor": np.float64(0.03)}),
                                      image)

if __name__ == "__main__":
    unittest.main()
