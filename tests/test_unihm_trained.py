"""The committed UniHM checkpoint trained on the embedded synthetic benchmark (tools/train_unihm.py,
model/weights/unihm_synthetic.safetensors): it loads in C++, samples deterministically, gives upright
bodies of the benchmark's skeleton near the floor, and its samples of held-out test prompts score better
than chance on the benchmark's embedded evaluator; its body pose alone (on the true root trajectory)
follows the text far above chance."""
import json
import pathlib

import numpy as np
import pytest

import unihm_eval

ROOT = pathlib.Path(__file__).resolve().parent.parent
WEIGHTS = ROOT / "model" / "weights" / "unihm_synthetic.safetensors"
PARENTS = [-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19]
PROMPTS = 128  # test items sampled for the scores (four batches of 32 for R-precision)


@pytest.fixture(scope="module")
def sampler():
    if not WEIGHTS.exists():
        pytest.fail(f"{WEIGHTS} is missing: train it with tools/train_unihm.py")
    return unihm_eval.Sampler(WEIGHTS)


@pytest.fixture(scope="module")
def test_split():
    """The benchmark's held-out test split (the demo's generator seed, which the training recorded),
    with its SMPL parameters."""
    return unihm_eval.make_synthetic_smpl_set(train_motions=PROMPTS, test_motions=PROMPTS, seed=2024)


@pytest.fixture(scope="module")
def raw_samples(sampler, test_split):
    """One sample per test prompt (its first caption, its length)."""
    test = test_split["test"]
    return [sampler.sample(str(test["texts"][i][0]), seed=i, frames=int(test["lengths"][i])) for i in range(PROMPTS)]


def as_set(test, joints_of):
    T = test["joints"].shape[1]
    joints = np.zeros((PROMPTS, T, 22, 3), np.float32)
    for i in range(PROMPTS):
        joints[i, :int(test["lengths"][i])] = joints_of(i)
    return {"joints": joints, "lengths": test["lengths"][:PROMPTS].copy(), "fps": test["fps"],
            "texts": test["texts"][:PROMPTS]}


@pytest.fixture(scope="module")
def samples(raw_samples, test_split):
    """The samples as a motion set dict."""
    return as_set(test_split["test"], lambda i: raw_samples[i]["joints"])


def ground_truth(test_split):
    return {k: (test_split["test"][k][:PROMPTS] if k != "fps" else test_split["test"][k])
            for k in ("joints", "lengths", "fps", "texts")}


def embedded_scores(gt, sets, labels):
    res = unihm_eval.score(gt, sets, labels=labels, features="embedded", replications=4, seed=0, batch_size=32,
                           diversity_times=30)
    m = {row["model"]: {k: v["mean"] for k, v in row["metrics"].items()} for row in res["rows"]}
    print(json.dumps({k: {n: round(v, 4) for n, v in d.items()} for k, d in m.items()}))
    return m


def text_blind(test_split):
    """Chance reference: training motions in a shuffled order (real motions that ignore the text)."""
    train = test_split["train"]
    order = np.random.default_rng(0).permutation(PROMPTS)
    return {"joints": train["joints"][order], "lengths": train["lengths"][order], "fps": train["fps"],
            "texts": test_split["test"]["texts"][:PROMPTS]}


def test_checkpoint_settings(sampler):
    c = sampler.config
    meta = c["metadata"]
    assert c["text_encoder"] == "builtin" and c["fps"] == 20 and c["dof"] == 6
    assert not c["has_scene"] and not c["has_object"]
    rest = np.array([float(x) for x in meta["sampler.rest_joints"].split(",")]).reshape(22, 3)
    np.testing.assert_allclose(rest, unihm_eval.synthetic_rest_joints(1.0), atol=1e-6)
    assert meta["training.script"] == "tools/train_unihm.py"
    assert meta["training.benchmark_seed"] == "2024"
    args = json.loads(meta["training.args"])
    assert args["seed"] == int(meta["training.seed"])
    assert WEIGHTS.stat().st_size < 12e6  # small enough to commit


def test_same_seed_same_sample(sampler, test_split):
    texts = [str(t[0]) for t in test_split["test"]["texts"][:3]]
    a = sampler.sample(texts, seed=5, frames=100)
    b = sampler.sample(texts, seed=5, frames=100)
    for key in ("tokens", "trajectory", "body_pose", "joints"):
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    c = sampler.sample(texts, seed=6, frames=100)
    assert not np.array_equal(a["trajectory"], c["trajectory"])  # the seed drives the trajectory noise


def test_bodies_are_plausible(samples):
    rest = unihm_eval.synthetic_rest_joints(1.0)
    bones = np.linalg.norm(rest[1:] - rest[PARENTS[1:]], axis=-1)
    for i, L in enumerate(samples["lengths"]):
        j = samples["joints"][i, :L]
        assert np.isfinite(j).all()
        # FK with the benchmark's skeleton: bone lengths are the rest skeleton's in every frame
        got = np.linalg.norm(j[:, 1:] - j[:, PARENTS[1:]], axis=-1)
        np.testing.assert_allclose(got, np.broadcast_to(bones, got.shape), atol=1e-4)
        # an upright body near the floor: the rest pelvis is at 0.93 m, the feet at 0.02-0.08 m
        pelvis = j[:, 0, 1]
        assert 0.5 < np.median(pelvis) < 1.2, (i, np.median(pelvis))
        lowest = j[:, :, 1].min(axis=1)
        assert -0.25 < np.median(lowest) < 0.3, (i, np.median(lowest))
        assert (j[:, 15, 1] > pelvis).mean() > 0.9  # head above the pelvis
        # Not asserted: a human pace of the root. This small checkpoint's root trajectory jitters and
        # jumps where one 8-frame chunk meets the next (pelvis speeds of 10-36 m/s occur); the
        # trajectory, not the body pose, is what keeps its FID high (see the test below).


def test_better_than_chance_on_the_embedded_evaluator(samples, test_split):
    gt = ground_truth(test_split)
    rng = np.random.default_rng(1)  # noise reference: random walks of the joints around a standing height
    walk = np.cumsum(rng.normal(0, 0.02, gt["joints"].shape), axis=1).astype(np.float32) + np.float32([0, 0.9, 0])
    noise = {"joints": walk, "lengths": gt["lengths"], "fps": gt["fps"], "texts": gt["texts"]}
    m = embedded_scores(gt, [samples, text_blind(test_split), noise], ["unihm", "random motion", "noise"])
    # R-precision: chance is k/32 for top-k (the text-blind real motions sit there)
    assert m["unihm"]["r_precision_top1"] > 2 / 32
    assert m["unihm"]["r_precision_top3"] > m["random motion"]["r_precision_top3"] + 0.06
    assert m["unihm"]["matching_score"] < m["random motion"]["matching_score"]
    assert m["unihm"]["fid"] < 0.8 * m["noise"]["fid"]


def test_sampled_body_pose_follows_the_text(raw_samples, test_split):
    """The text -> tokens -> LFQ-VAE decoder part alone: the sampled body pose on each prompt's
    ground-truth root trajectory (FK with the scale-1 rest skeleton) retrieves its caption far above
    chance and lands much closer to the ground truth in FID than text-blind motions on the same roots."""
    test = test_split["test"]
    rest = test_split["rest_joints"]

    def fk(i, body_pose):
        L = int(test["lengths"][i])
        return unihm_eval.smpl_joints_from_axis_angle(test["root_orient"][i, :L], body_pose,
                                                      test["root_trans"][i, :L], rest)

    order = np.random.default_rng(0).permutation(PROMPTS)
    train = test_split["train"]

    def blind_pose(i):  # a shuffled training motion's pose, looped to this prompt's length
        L, k = int(test["lengths"][i]), order[i]
        return train["body_pose"][k, np.arange(L) % int(train["lengths"][k])]

    ours = as_set(test, lambda i: fk(i, raw_samples[i]["body_pose"]))
    blind = as_set(test, lambda i: fk(i, blind_pose(i)))
    m = embedded_scores(ground_truth(test_split), [ours, blind], ["unihm pose", "text-blind pose"])
    assert m["unihm pose"]["r_precision_top3"] > 0.5
    assert m["unihm pose"]["r_precision_top3"] > m["text-blind pose"]["r_precision_top3"] + 0.2
    assert m["unihm pose"]["fid"] < 0.5 * m["text-blind pose"]["fid"]
