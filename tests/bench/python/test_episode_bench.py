"""usvs.load_scene, usvs.run_episode, usvs.bench: results, trace columns, bad input."""
import os
import tempfile
import unittest

import numpy as np

import usvs


class SceneEpisodeTest(unittest.TestCase):
    def test_load_scene_applies_overrides_from_a_dict_or_a_list(self):
        scene = usvs.load_scene("asymmetric", overrides={"servo.gain": 0.5, "arm.mode": "kinematic",
                                                         "start.offset": [0.002, 0, 0, 0, 0, 0.03]})
        self.assertEqual(scene.name, "asymmetric")
        self.assertEqual(scene.config["servo"]["gain"], 0.5)
        self.assertEqual(scene.config["arm"]["mode"], "kinematic")
        same = usvs.load_scene("asymmetric", overrides=["servo.gain=0.5"])
        self.assertEqual(same.config["servo"]["gain"], 0.5)
        self.assertIn("asymmetric", usvs.scene_names())

    def test_a_scenes_feature_names_follow_its_orientation_setting(self):
        # The anatomy scene holds the eccentricity vector in alpha's and phi1's slots.
        self.assertEqual(usvs.load_scene("asymmetric").feature_names, list(usvs.FEATURE_NAMES))
        anatomy = usvs.load_scene("anatomy")
        self.assertEqual(anatomy.feature_names, ["xg", "yg", "ecc_cos", "sqrt_a", "ecc_sin", "phi2"])
        self.assertEqual(anatomy.features, ["xg", "yg", "ecc_cos", "sqrt_a", "ecc_sin"])

    def test_bad_scene_input_names_the_field_the_value_and_what_was_expected(self):
        with self.assertRaises(ValueError) as caught:
            usvs.load_scene("asymmetric", overrides={"servo.gain": -1})
        # Python's overrides are named as such, by their key (not as the command line's --set).
        self.assertEqual(str(caught.exception), "usvs.load_scene overrides: servo.gain = -1: expected a number in (0, 10]")
        self.assertEqual(caught.exception.field, "servo.gain")
        with self.assertRaises(ValueError) as caught:
            usvs.load_scene("asymmetric", overrides={"servo.gian": 1})
        self.assertIn("did you mean servo.gain", str(caught.exception))
        with self.assertRaises(FileNotFoundError) as caught:
            usvs.load_scene("no-such-scene")
        self.assertIn("no-such-scene", str(caught.exception))

    def test_run_episode_returns_the_summary_and_the_trace_as_columns(self):
        scene = usvs.load_scene("asymmetric", overrides={"arm.mode": "kinematic"})
        result = usvs.run_episode(scene, seed=1)
        self.assertTrue(result["converged"], result["reason"])
        self.assertEqual(result["outcome"], "recovered")
        self.assertLess(result["position_error_mm"], 0.05)
        trace = result["trace"]
        n = len(trace["time"])
        self.assertEqual(n, result["iterations"])  # offset start: servo rows only
        for key in ("s", "s_desired", "error", "v_command", "v_achieved", "pose"):
            self.assertEqual(trace[key].shape, (n, 6), key)
        self.assertEqual(trace["joints"].shape, (n, 6))
        self.assertTrue(np.all(trace["phase"] == "servo"))
        self.assertTrue(np.all(np.diff(trace["time"]) > 0))
        # The trace ends at the converged error; the same seed gives the same trace.
        again = usvs.run_episode(scene, seed=1)
        np.testing.assert_array_equal(again["trace"]["s"], trace["s"])
        # Overrides straight into run_episode, and the move-away phase of a velocity start.
        mf = usvs.run_episode("asymmetric-model-free", seed=0,
                              overrides={"arm.mode": "kinematic", "stop.max_iterations": 5})
        self.assertEqual(mf["status"], "max_iterations")
        self.assertEqual(int((mf["trace"]["phase"] == "move_away").sum()), 100)

    def test_bench_runs_a_suite_and_returns_its_rows(self):
        with tempfile.TemporaryDirectory() as out:
            rows = usvs.bench("paper", trials=1, jobs=2, out=out)
            self.assertTrue(os.path.exists(os.path.join(out, "results.csv")))
        self.assertGreater(len(rows), 1)
        self.assertEqual([r["job"] for r in rows], list(range(len(rows))))
        for r in rows:
            self.assertIn(r["outcome"], ("recovered", "unobservable", "ambiguous", r["status"]))
            self.assertEqual(r["start"].shape, (6,))
            # The goal's measure, kept for untraced batch episodes too (a mean, so near the final value).
            self.assertGreaterEqual(r["position_error_mm_last25"], 0.0)
            self.assertGreaterEqual(r["rotation_error_deg_last25"], 0.0)
            # The target's sensitivity to a 0.1 mm contour error (positive for every captured target,
            # nan where its features are undefined).
            self.assertIn("contour_error_position_mm", r)
            self.assertIn("contour_error_rotation_deg", r)
        self.assertGreater(sum(r["contour_error_position_mm"] > 0 for r in rows), len(rows) // 2)
        self.assertGreater(sum(r["converged"] for r in rows), len(rows) // 2)
        with self.assertRaises(FileNotFoundError):
            usvs.bench("no-such-suite", trials=1)
        with self.assertRaisesRegex(ValueError, "jobs"):
            usvs.bench("paper", trials=1, jobs=0)


if __name__ == "__main__":
    unittest.main()
