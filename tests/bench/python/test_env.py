"""usvs.Env: the Gymnasium interface, the paper's law through it, seeding, spaces, images, the GIL."""
import sys
import threading
import time
import unittest

import numpy as np

import usvs

KINEMATIC = {"arm.mode": "kinematic"}


class EnvTest(unittest.TestCase):
    def test_spaces_describe_shapes_dtypes_and_bounds(self):
        env = usvs.Env("asymmetric", overrides=KINEMATIC, max_translation_speed=0.05, max_rotation_speed=0.5)
        self.assertEqual(env.action_space.shape, (6,))
        self.assertEqual(env.action_space.dtype, np.float64)
        np.testing.assert_array_equal(env.action_space.high, [0.05] * 3 + [0.5] * 3)
        np.testing.assert_array_equal(env.action_space.low, -env.action_space.high)
        self.assertEqual(env.observation_space.shape, (12,))
        obs, info = env.reset(seed=0)
        self.assertTrue(env.observation_space.contains(obs))
        self.assertEqual(obs.dtype, np.float64)
        np.testing.assert_array_equal(obs[:6], env.features)
        np.testing.assert_array_equal(obs[6:], env.error)
        self.assertEqual(info["step"], 0)
        self.assertIsNone(info["status"])
        normalized = usvs.Env("asymmetric", overrides=KINEMATIC, normalized_action=True)
        np.testing.assert_array_equal(normalized.action_space.high, np.ones(6))

    def test_the_papers_law_through_step_converges_to_the_target(self):
        env = usvs.Env("asymmetric", overrides=KINEMATIC)
        obs, info = env.reset(seed=0)
        start_error = env.position_error_mm
        self.assertGreater(start_error, 1.0)
        rewards = []
        terminated = truncated = False
        while not (terminated or truncated):
            obs, reward, terminated, truncated, info = env.step(env.expert_action())
            rewards.append(reward)
        self.assertTrue(terminated)
        self.assertFalse(truncated)
        self.assertTrue(info["converged"], info["reason"])
        self.assertEqual(info["status"], "converged")
        self.assertLess(env.position_error_mm, 0.05)
        self.assertLess(np.abs(env.normalized_error).max(), 1e-3)
        np.testing.assert_array_equal(obs[6:], env.error)
        # The reward rises as the error falls, and the last one carries the success bonus.
        self.assertLess(rewards[0], rewards[len(rewards) // 2])
        self.assertGreater(rewards[-1], 9.0)

    def test_env_with_the_law_matches_run_episode(self):
        scene = usvs.load_scene("asymmetric", overrides=KINEMATIC)
        episode = usvs.run_episode(scene, seed=4)
        servo = episode["trace"]["phase"] == "servo"
        s_trace = episode["trace"]["s"][servo]
        env = usvs.Env(scene)
        obs, _ = env.reset(seed=4)
        seen = [obs[:6]]
        done = False
        while not done:
            obs, _, terminated, truncated, _ = env.step(env.expert_action())
            done = terminated or truncated
            seen.append(obs[:6])
        self.assertEqual(len(seen), episode["iterations"])
        np.testing.assert_array_equal(np.array(seen), s_trace)
        # The env's episode is scored as usvs run scores it: the same summary.
        summary = env.episode_summary()
        for key in ("outcome", "status", "iterations", "position_error_mm", "rotation_error_deg",
                    "interaction_rank_at_target", "true_image_error", "linear_image_error"):
            self.assertEqual(summary[key], episode[key], key)
        self.assertEqual(summary["outcome"], "recovered")

    def test_episode_summary_only_after_the_end_and_for_the_agents_own_run(self):
        env = usvs.Env("asymmetric", overrides=KINEMATIC, max_steps=3)
        env.reset(seed=1)
        with self.assertRaises(RuntimeError):
            env.episode_summary()
        for _ in range(3):
            *_, terminated, truncated, _ = env.step(np.zeros(6))
        self.assertTrue(truncated and not terminated)
        summary = env.episode_summary()
        self.assertEqual(summary["outcome"], "failed")
        self.assertEqual(summary["iterations"], 4)  # the images servoed: the first, then one per step
        self.assertAlmostEqual(summary["position_error_mm"], env.position_error_mm, places=9)
        env.reset(seed=1)  # a new episode: no summary until it ends
        with self.assertRaises(RuntimeError):
            env.episode_summary()

    def test_same_seed_reproduces_the_observations(self):
        env = usvs.Env("soft-tissue", overrides={"arm.mode": "kinematic", "start.iterations": 20})

        def roll(seed):
            obs, _ = env.reset(seed=seed)
            out = [obs]
            for _ in range(10):
                out.append(env.step(env.expert_action())[0])
            return np.array(out)

        a, b, c = roll(3), roll(3), roll(4)
        np.testing.assert_array_equal(a, b)
        self.assertFalse(np.array_equal(a, c))
        # Without a seed, resets follow a sequence fixed by the last seed.
        env.reset(seed=3)
        first = env.reset()[0]
        env.reset(seed=3)
        np.testing.assert_array_equal(env.reset()[0], first)

    def test_start_offset_option_and_normalized_actions(self):
        env = usvs.Env("asymmetric", overrides=KINEMATIC, normalized_action=True, max_translation_speed=0.02)
        obs, _ = env.reset(seed=0, options={"start_offset": [0.003, 0, 0, 0, 0, 0]})
        self.assertAlmostEqual(env.position_error_mm, 3.0, places=6)
        self.assertAlmostEqual(obs[6], -0.003, places=7)
        # -1 in x for one 40 ms step at 2 cm/s: 0.8 mm back toward the target (clipped beyond -1).
        obs, *_ = env.step([-5, 0, 0, 0, 0, 0])
        self.assertAlmostEqual(env.position_error_mm, 3.0 - 0.8, delta=0.01)
        with self.assertRaisesRegex(ValueError, "start_offset"):
            env.reset(options={"start_offset": [0, 0]})
        with self.assertRaisesRegex(ValueError, "expected only"):
            env.reset(options={"typo": 1})

    def test_binary_image_observation(self):
        env = usvs.Env("asymmetric", overrides=KINEMATIC, image="binary")
        obs, _ = env.reset(seed=0)
        self.assertIsInstance(obs, dict)
        image = obs["image"]
        self.assertEqual(image.dtype, np.uint8)
        self.assertEqual(image.shape, env.observation_space["image"].shape)
        self.assertTrue(env.observation_space.contains(obs))
        self.assertEqual(set(np.unique(image)), {0, 255})
        # The pixel count times the pixel area is the section's area (sqrt_a feature squared).
        pixel = env.scene.config["probe"]["pixel_size"]
        area = (image > 0).sum() * pixel**2
        self.assertAlmostEqual(area, env.features[3] ** 2, delta=0.02 * env.features[3] ** 2)

    def test_bmode_image_observation_is_the_image_the_snake_read(self):
        overrides = dict(KINEMATIC, **{"stop.max_iterations": 30})
        env = usvs.Env("soft-tissue-bmode", overrides=overrides, image="bmode")
        obs, info = env.reset(seed=1)
        image = obs["image"]
        self.assertEqual(image.dtype, np.uint8)
        self.assertEqual(image.shape, env.observation_space["image"].shape)
        self.assertTrue(env.observation_space.contains(obs))
        self.assertEqual(info["snake"]["status"], "ok")
        self.assertGreater(info["snake"]["iterations"], 0)
        config = env.scene.config  # the images before this one: s*'s, then the move-away's
        self.assertEqual(info["snake"]["frame"], config["sensing"]["desired_average_frames"] + config["start"]["iterations"])
        # Grey levels, not labels: speckle spans many of them. The gelatin echoes, the water does
        # not: inside the true section (the binary image of the same scene and seed) it is bright.
        self.assertGreater(len(np.unique(image)), 100)
        binary = usvs.Env("soft-tissue-bmode", overrides=overrides, image="binary")
        inside = binary.reset(seed=1)[0]["image"] > 0
        self.assertGreater(image[inside].mean(), image[~inside].mean() + 60)
        # The env's features are those of the episode, which sees the snake's contour.
        episode = usvs.run_episode(usvs.load_scene("soft-tissue-bmode", overrides), seed=1)
        servo = episode["trace"]["phase"] == "servo"
        np.testing.assert_array_equal(obs["features"][:6], episode["trace"]["s"][servo][0])
        # The episode's trace carries the snake's state per row, the env's info the same state.
        self.assertEqual(episode["trace"]["snake_status"][servo][0], info["snake"]["status"])
        self.assertEqual(episode["trace"]["snake_iterations"][servo][0], info["snake"]["iterations"])
        self.assertEqual(episode["trace"]["snake_lost_rays"][servo][0], info["snake"]["lost_rays"])
        self.assertEqual(episode["trace"]["snake_energy"][servo][0], info["snake"]["energy"])
        self.assertNotIn("snake_status", usvs.run_episode(usvs.load_scene("asymmetric", KINEMATIC))["trace"])
        obs2, _, _, _, info = env.step(env.expert_action())
        self.assertFalse(np.array_equal(obs2["image"], image))
        np.testing.assert_array_equal(obs2["features"][:6], episode["trace"]["s"][servo][1])
        # A scene on the geometry has no B-mode image to give.
        with self.assertRaisesRegex(ValueError, "sensing.source"):
            usvs.Env("asymmetric", image="bmode")

    def test_episode_ends_and_bad_actions(self):
        env = usvs.Env("asymmetric", overrides=KINEMATIC, max_steps=2)
        env.reset(seed=0)
        with self.assertRaisesRegex(ValueError, "action"):
            env.step([0, 0, 0])
        with self.assertRaisesRegex(ValueError, "finite"):
            env.step([0, 0, float("inf"), 0, 0, 0])
        self.assertFalse(env.step(np.zeros(6))[3])
        obs, reward, terminated, truncated, info = env.step(np.zeros(6))
        self.assertTrue(truncated)
        self.assertFalse(terminated)
        self.assertEqual(info["status"], "max_iterations")
        with self.assertRaisesRegex(RuntimeError, "reset"):
            env.step(np.zeros(6))
        # Out of the image: a failure, with the penalty.
        env = usvs.Env("asymmetric", overrides=KINEMATIC)
        env.reset(seed=0)
        obs, reward, terminated, truncated, info = env.step([0.1, 0, 0, 0, 0, 0])
        for _ in range(40):
            if terminated:
                break
            obs, reward, terminated, truncated, info = env.step([0.1, 0, 0, 0, 0, 0])
        self.assertTrue(terminated)
        self.assertFalse(info["converged"])
        self.assertLess(reward, -9.0)
        with self.assertRaisesRegex(ValueError, "image"):
            usvs.Env("asymmetric", image="b-mode")

    def test_step_releases_the_gil(self):
        # Dynamic physics and the image make each C++ step long enough (~0.5 ms) for the waiting
        # thread to be woken while it runs.
        env = usvs.Env("asymmetric", image="binary", max_steps=100000)
        env.reset(seed=0)
        count = [0]
        stop = threading.Event()

        def count_while_waiting():
            while not stop.is_set():
                count[0] += 1
                time.sleep(0)

        interval = sys.getswitchinterval()
        # With a long switch interval a thread waiting for the GIL gets it only when it is released.
        sys.setswitchinterval(5.0)
        thread = threading.Thread(target=count_while_waiting)
        try:
            thread.start()
            time.sleep(0.01)
            action = np.zeros(6)
            before = count[0]
            for _ in range(100):
                env.step(action)
            during = count[0] - before
        finally:
            stop.set()
            sys.setswitchinterval(interval)
            thread.join()
        self.assertGreater(during, 0)


class VecEnvTest(unittest.TestCase):
    def test_rows_are_the_envs_of_their_seeds_and_threads_change_nothing(self):
        one = usvs.VecEnv("asymmetric", num_envs=3, threads=1, overrides=KINEMATIC)
        two = usvs.VecEnv("asymmetric", num_envs=3, threads=2, overrides=KINEMATIC)
        obs1, infos = one.reset(seed=5)
        obs2, _ = two.reset(seed=5)
        self.assertEqual(obs1.shape, (3, 12))
        np.testing.assert_array_equal(infos["episode_seed"], [5, 6, 7])
        np.testing.assert_array_equal(obs1, obs2)
        single = usvs.Env("asymmetric", overrides=KINEMATIC)
        single.reset(seed=6)
        np.testing.assert_array_equal(obs1[1, :6], single.features)
        for _ in range(20):
            actions = one.expert_actions()
            np.testing.assert_array_equal(actions, two.expert_actions())
            np.testing.assert_array_equal(actions[1], single.expert_action())
            obs1, rewards, terminated, truncated, infos = one.step(actions)
            obs2, rewards2, _, _, _ = two.step(actions)
            expected, reward, _, _, _ = single.step(actions[1])
            np.testing.assert_array_equal(obs1, obs2)
            np.testing.assert_array_equal(rewards, rewards2)
            np.testing.assert_array_equal(obs1[1], expected)
            self.assertEqual(rewards[1], reward)
        self.assertEqual(rewards.dtype, np.float64)
        self.assertEqual(terminated.dtype, np.bool_)

    def test_spaces_images_and_bad_input(self):
        env = usvs.VecEnv("asymmetric", num_envs=2, threads=2, overrides=KINEMATIC, image="binary", max_steps=2)
        obs, _ = env.reset()
        self.assertEqual(obs["image"].shape, (2,) + env.image_shape)
        self.assertTrue(env.single_observation_space.contains({"features": obs["features"][0], "image": obs["image"][0]}))
        self.assertEqual(env.action_space.shape, (2, 6))
        for _ in range(2):
            obs, rewards, terminated, truncated, infos = env.step(np.zeros((2, 6)))
        np.testing.assert_array_equal(truncated, [True, True])
        obs, rewards, terminated, truncated, infos = env.step(np.zeros((2, 6)))  # the autoreset step
        np.testing.assert_array_equal(rewards, [0, 0])
        np.testing.assert_array_equal(truncated, [False, False])
        with self.assertRaises(ValueError):
            env.step(np.zeros((3, 6)))
        with self.assertRaises(ValueError):
            usvs.VecEnv("asymmetric", num_envs=0)


if __name__ == "__main__":
    unittest.main()
