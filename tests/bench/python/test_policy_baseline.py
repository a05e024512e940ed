"""scripts/train_policy.py and scripts/evaluate_policy.py: the learned baseline's statistics, the
policy's two forward passes, and a tiny train-and-score run (the PyTorch parts skip without
Debian's python3-torch)."""
import importlib.util
import json
import math
import os
import subprocess
import sys
import tempfile
import unittest

SCRIPTS = os.path.join(os.environ.get("USVS_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "../../..")),
                       "scripts")
sys.path.insert(0, SCRIPTS)
import evaluate_policy  # noqa: E402

HAVE_TORCH = importlib.util.find_spec("torch") is not None


class StatisticsTest(unittest.TestCase):
    def test_exact_mcnemar_is_the_two_sided_binomial_tail_of_the_discordant_pairs(self):
        self.assertAlmostEqual(evaluate_policy.mcnemar_exact(0, 8), 2 / 2 ** 8)
        self.assertAlmostEqual(evaluate_policy.mcnemar_exact(1, 9), 2 * (1 + 10) / 2 ** 10)
        self.assertEqual(evaluate_policy.mcnemar_exact(3, 3), 1.0)
        self.assertEqual(evaluate_policy.mcnemar_exact(0, 0), 1.0)
        self.assertEqual(evaluate_policy.mcnemar_exact(2, 7), evaluate_policy.mcnemar_exact(7, 2))

    def test_wilson_interval_closed_form(self):
        lo, hi = evaluate_policy.wilson(5, 10)
        self.assertAlmostEqual(lo, 0.2365931, places=6)
        self.assertAlmostEqual(hi, 0.7634069, places=6)
        lo, hi = evaluate_policy.wilson(0, 20)
        self.assertEqual(lo, 0.0)
        self.assertAlmostEqual(hi, 0.1611251, places=6)
        self.assertTrue(all(math.isnan(v) for v in evaluate_policy.wilson(0, 0)))

    def test_seed_ranges(self):
        self.assertEqual(evaluate_policy.seed_range("0-3"), [0, 1, 2, 3])
        self.assertEqual(evaluate_policy.seed_range("7"), [7])


@unittest.skipUnless(HAVE_TORCH, "python3-torch is not installed")
class PolicyTest(unittest.TestCase):
    def setUp(self):
        import numpy as np
        import torch
        import train_policy
        self.np, self.torch, self.tp = np, torch, train_policy
        torch.manual_seed(3)
        self.obs = np.random.default_rng(1).normal(size=(5, 12))

    def random_policy(self, architecture):
        policy = self.tp.Policy(hidden=16, architecture=architecture)
        with self.torch.no_grad():
            for name in ("obs_mean", "obs_std", "err_std", "act_std"):
                getattr(policy, name).uniform_(0.5, 2.0)
        policy.refresh()
        return policy

    def test_numpy_twist_is_the_torch_forward(self):
        for architecture in ("gain", "mlp"):
            policy = self.random_policy(architecture)
            with self.torch.no_grad():
                expected = (policy(self.torch.as_tensor(self.obs, dtype=self.torch.float32)) * policy.act_std).numpy()
            self.np.testing.assert_allclose(policy.twist(self.obs), expected, rtol=1e-4, atol=1e-5,
                                            err_msg=architecture)

    def test_gain_policy_is_still_at_the_target_and_the_mlp_is_not(self):
        at_target = self.obs.copy()
        at_target[:, 6:] = 0
        self.np.testing.assert_array_equal(self.random_policy("gain").twist(at_target), 0)
        self.assertGreater(self.np.abs(self.random_policy("gain").twist(self.obs)).min(), 0)
        # The plain network has no such structure: its twist at e = 0 is whatever it learnt.
        self.assertGreater(self.np.abs(self.random_policy("mlp").twist(at_target)).max(), 1e-3)

    def test_tiny_training_and_scoring_run_end_to_end(self):
        env = dict(os.environ)
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "p.pt")
            subprocess.run([sys.executable, os.path.join(SCRIPTS, "train_policy.py"), "--minutes", "0.01",
                            "--organs", "1", "--validation-organs", "1", "--envs", "4", "--steps", "40", "--threads", "1",
                            "--out", path],
                           check=True, env=env, capture_output=True, text=True)
            out = os.path.join(tmp, "eval")
            run = subprocess.run([sys.executable, os.path.join(SCRIPTS, "evaluate_policy.py"), path,
                                  "--organ-seeds", "0-1", "--trials", "1", "--out", out],
                                 check=True, env=env, capture_output=True, text=True)
            with open(os.path.join(out, "summary.json")) as f:
                summary = json.load(f)
            law = summary["methods"]["law"]
            self.assertEqual(law["trials"], 2)
            # The law's trials are usvs run's: the anatomy-single-plane scene recovers organs 0 and 1 there.
            self.assertEqual(law["recovered"], 2, run.stdout)
            self.assertIn("exact McNemar", run.stdout)
            with open(os.path.join(out, "results.csv")) as f:
                self.assertEqual(len(f.read().strip().splitlines()), 1 + 4)  # header, 2 trials x 2 methods
            # Overlapping the training organs is refused.
            bad = subprocess.run([sys.executable, os.path.join(SCRIPTS, "evaluate_policy.py"), path,
                                  "--organ-seeds", "10000-10001", "--out", out], env=env, capture_output=True,
                                 text=True)
            self.assertEqual(bad.returncode, 2)
            self.assertIn("overlaps the training organs", bad.stderr)
            # ... and the validation organs the kept round was chosen on.
            bad = subprocess.run([sys.executable, os.path.join(SCRIPTS, "evaluate_policy.py"), path,
                                  "--organ-seeds", "15000", "--out", out], env=env, capture_output=True, text=True)
            self.assertEqual(bad.returncode, 2)
            self.assertIn("overlaps the validation organs", bad.stderr)


if __name__ == "__main__":
    unittest.main()
