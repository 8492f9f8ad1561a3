"""The adapters (baselines/): other systems' outputs in their real layouts -> motion sets, through
the Python functions unihm_eval.convert_* and `unihm-eval convert`. Every bad layout raises
InputError naming the file and key (CLI: exit 2, nothing written)."""
import os
import subprocess

import numpy as np
import pytest

import unihm_eval as ue

C = np.array([[1, 0, 0], [0, 0, 1], [0, -1, 0]], np.float64)  # z-up -> y-up: (x, y, z) -> (x, z, -y)


def run(cli, *args):
    return subprocess.run([cli, *map(str, args)], capture_output=True, text=True, timeout=300)


def assert_refused(cli, out, *args, words=()):
    r = run(cli, "convert", *args, "--out", out)
    assert r.returncode == 2, r.stdout + r.stderr
    for w in words:
        assert w in r.stderr, r.stderr
    assert not os.path.exists(out)
    return r


def rand_joints(rng, *shape):
    return rng.normal(0, 0.3, size=shape).astype(np.float32)


# ------------------------------------------------------------------ MDM
def write_mdm(path, num_samples=2, reps=3, t=12, seed=0, override=None):
    rng = np.random.default_rng(seed)
    n = num_samples * reps
    d = dict(motion=rand_joints(rng, n, 22, 3, t), text=[f"prompt {i % num_samples}" for i in range(n)],
             lengths=rng.integers(1, t + 1, size=n), num_samples=num_samples, num_repetitions=reps)
    d.update(override or {})
    for k in [k for k, v in d.items() if v is None]:
        del d[k]
    np.save(path, d)
    return d


def test_mdm_transposes_and_groups(tmp_path):
    d = write_mdm(tmp_path / "results.npy")
    s = ue.convert_mdm(tmp_path / "results.npy")
    assert s["joints"].shape == (6, 12, 22, 3)
    np.testing.assert_array_equal(s["joints"], d["motion"].transpose(0, 3, 1, 2))
    # a single element, by hand: joints[i, t, j, c] = motion[i, j, c, t]
    assert s["joints"][4, 7, 15, 2] == d["motion"][4, 15, 2, 7]
    np.testing.assert_array_equal(s["lengths"], d["lengths"])
    assert list(s["texts"]) == d["text"]
    np.testing.assert_array_equal(s["group"], [0, 1, 0, 1, 0, 1])  # rep * num_samples + sample
    assert s["fps"] == 20.0
    ue.save_motion_set(tmp_path / "mdm.npz", **s)
    back = ue.load_motion_set(tmp_path / "mdm.npz")
    np.testing.assert_array_equal(back["group"], s["group"])


def test_mdm_single_repetition_has_no_group(tmp_path):
    write_mdm(tmp_path / "r.npy", num_samples=4, reps=1)
    s = ue.convert_mdm(tmp_path / "r.npy")
    assert "group" not in s and s["joints"].shape[0] == 4


@pytest.mark.parametrize("override, key, words", [
    (dict(lengths=None), "lengths", "missing key"),
    (dict(motion=np.zeros((6, 12, 22, 3), np.float32)), "motion", "(N, 22, 3, T)"),
    (dict(num_samples=5), "motion", "num_samples x num_repetitions"),
    (dict(lengths=np.array([1, 2, 3, 4, 5, 13])), "lengths", "sample 5"),
    (dict(text=["a"] * 5), "text", "5 captions for 6 motions"),
    (dict(text=["a"] * 5 + [3]), "text", "not a string"),
])
def test_mdm_wrong_layout(tmp_path, override, key, words):
    write_mdm(tmp_path / "results.npy", override=override)
    with pytest.raises(ue.InputError) as e:
        ue.convert_mdm(tmp_path / "results.npy")
    msg = str(e.value)
    assert "results.npy" in msg and f"'{key}'" in msg and words in msg, msg


def test_mdm_not_a_dict(tmp_path):
    np.save(tmp_path / "results.npy", np.zeros((2, 22, 3, 5), np.float32))
    with pytest.raises(ue.InputError, match=r"results\.npy.*np\.save of a dict"):
        ue.convert_mdm(tmp_path / "results.npy")
    with pytest.raises(ue.InputError, match="no such file"):
        ue.convert_mdm(tmp_path / "missing.npy")


def test_mdm_cli_points_to_python(cli, tmp_path):
    write_mdm(tmp_path / "results.npy")
    r = assert_refused(cli, tmp_path / "out.npz", "--from", "mdm", tmp_path / "results.npy",
                       words=("results.npy", "ue.convert_mdm(", "save_motion_set("))
    # the printed command works as given (with this build's module path)
    line = [l for l in r.stderr.splitlines() if "python3 -c" in l][0].strip()
    code = line.split('-c "', 1)[1].rsplit('"', 1)[0]
    env = dict(os.environ, PYTHONPATH=os.path.dirname(ue.__file__))
    subprocess.run(["/usr/bin/python3", "-c", code], check=True, env=env, timeout=120)
    s = ue.load_motion_set(tmp_path / "out.npz")
    assert s["joints"].shape == (6, 12, 22, 3)


# ------------------------------------------------------------------ T2M-GPT
def test_t2m_gpt_folder_with_side_captions(cli, tmp_path):
    rng = np.random.default_rng(1)
    a, b = rand_joints(rng, 1, 5, 22, 3), rand_joints(rng, 1, 8, 22, 3)
    np.save(tmp_path / "b_pred.npy", b)
    np.save(tmp_path / "a_pred.npy", a)
    (tmp_path / "a.txt").write_text("a man walks\n\na man strolls\n")
    (tmp_path / "b.txt").write_text("jumping#jump/VERB#0.0#0.0\n")
    (tmp_path / "notes.md").write_text("ignored")
    s = ue.convert_t2m_gpt(tmp_path)
    assert s["joints"].shape == (2, 8, 22, 3)
    np.testing.assert_array_equal(s["lengths"], [5, 8])
    np.testing.assert_array_equal(s["joints"][0, :5], a[0])
    assert not s["joints"][0, 5:].any()
    np.testing.assert_array_equal(s["joints"][1], b[0])
    assert s["texts"].tolist() == [["a man walks", "a man strolls"], ["jumping#jump/VERB#0.0#0.0", ""]]
    out = tmp_path / "out" / "t.npz"
    out.parent.mkdir()
    r = run(cli, "convert", "--from", "t2m-gpt", tmp_path, "--out", out)
    assert r.returncode == 0, r.stderr
    assert "2 motions" in r.stdout
    np.testing.assert_array_equal(ue.load_motion_set(out)["joints"], s["joints"])


def test_t2m_gpt_captions_file(tmp_path):
    np.save(tmp_path / "x_pred.npy", np.zeros((1, 3, 22, 3), np.float32))
    np.save(tmp_path / "y_pred.npy", np.ones((1, 4, 22, 3), np.float64))
    (tmp_path / "caps.tsv").write_text("y\tsecond\nx\tfirst\ny\tsecond again\n")
    s = ue.convert_t2m_gpt(tmp_path, captions=tmp_path / "caps.tsv")
    assert s["texts"].tolist() == [["first", ""], ["second", "second again"]]
    (tmp_path / "bad.tsv").write_text("x\tfirst\nz\tnobody\n")
    with pytest.raises(ue.InputError, match=r"bad\.tsv: key 'z'"):
        ue.convert_t2m_gpt(tmp_path, captions=tmp_path / "bad.tsv")
    (tmp_path / "short.tsv").write_text("x\tfirst\n")
    with pytest.raises(ue.InputError, match=r"short\.tsv: key 'y': no caption"):
        ue.convert_t2m_gpt(tmp_path, captions=tmp_path / "short.tsv")


def test_t2m_gpt_wrong_layout(cli, tmp_path):
    np.save(tmp_path / "a_pred.npy", np.zeros((5, 22, 3), np.float32))  # MoMask's layout, not T2M-GPT's
    with pytest.raises(ue.InputError, match=r"a_pred\.npy.*\(1, T, 22, 3\).*\(5, 22, 3\)"):
        ue.convert_t2m_gpt(tmp_path)
    assert_refused(cli, tmp_path / "o.npz", "--from", "t2m-gpt", tmp_path, words=("a_pred.npy", "(1, T, 22, 3)"))


def test_t2m_gpt_missing_side_caption_and_nan(cli, tmp_path):
    np.save(tmp_path / "a_pred.npy", np.zeros((1, 5, 22, 3), np.float32))
    np.save(tmp_path / "b_pred.npy", np.zeros((1, 5, 22, 3), np.float32))
    (tmp_path / "a.txt").write_text("walk\n")
    assert_refused(cli, tmp_path / "o.npz", "--from", "t2m-gpt", tmp_path, words=("b.txt", "missing caption file"))
    bad = np.zeros((1, 5, 22, 3), np.float32)
    bad[0, 3, 7, 1] = np.nan
    np.save(tmp_path / "b_pred.npy", bad)
    (tmp_path / "b.txt").write_text("walk\n")
    assert_refused(cli, tmp_path / "o.npz", "--from", "t2m-gpt", tmp_path,
                   words=("b_pred.npy", "non-finite", "frame 3, joint 7"))
    assert_refused(cli, tmp_path / "o.npz", "--from", "t2m-gpt", tmp_path / "nowhere", words=("nowhere", "not a folder"))


# ------------------------------------------------------------------ MoMask
def write_momask(folder, rng, items):
    arrays = {}
    for k, r, L in items:
        a = rand_joints(rng, L, 22, 3)
        arrays[(k, r)] = a
        np.save(folder / f"sample{k}_repeat{r}_len{L}.npy", a)
        np.save(folder / f"sample{k}_repeat{r}_len{L}_ik.npy", a + 1)
        (folder / f"sample{k}_repeat{r}_len{L}.mp4").write_bytes(b"")
    return arrays


def test_momask_grouping_and_order(cli, tmp_path):
    rng = np.random.default_rng(2)
    arrays = write_momask(tmp_path, rng, [(1, 0, 6), (0, 1, 4), (0, 0, 5), (10, 0, 3), (2, 0, 7)])
    (tmp_path / "prompts.txt").write_text("a man walks#5\nrun#fast\nsit\n\n")
    with pytest.raises(ue.InputError, match=r"prompts\.txt.*3 prompt lines.*sample 10"):
        ue.convert_momask(tmp_path, prompts=tmp_path / "prompts.txt")
    os.remove(tmp_path / "sample10_repeat0_len3.npy")
    os.remove(tmp_path / "sample10_repeat0_len3_ik.npy")
    s = ue.convert_momask(tmp_path, prompts=tmp_path / "prompts.txt")
    order = [(0, 0), (0, 1), (1, 0), (2, 0)]
    np.testing.assert_array_equal(s["group"], [0, 0, 1, 2])
    np.testing.assert_array_equal(s["lengths"], [5, 4, 6, 7])
    for i, key in enumerate(order):
        L = arrays[key].shape[0]
        np.testing.assert_array_equal(s["joints"][i, :L], arrays[key])
    assert s["texts"].tolist() == [["a man walks"], ["a man walks"], ["run#fast"], ["sit"]]
    ik = ue.convert_momask(tmp_path, ik=True)
    np.testing.assert_array_equal(ik["joints"][1, :4], arrays[(0, 1)] + 1)
    assert "texts" not in ik
    out = tmp_path / "m.npz"
    r = run(cli, "convert", "--from", "momask", tmp_path, "--captions", tmp_path / "prompts.txt", "--out", out)
    assert r.returncode == 0, r.stderr
    np.testing.assert_array_equal(ue.load_motion_set(out)["group"], [0, 0, 1, 2])


def test_momask_length_mismatch(cli, tmp_path):
    np.save(tmp_path / "sample0_repeat0_len5.npy", np.zeros((5, 22, 3), np.float32))
    np.save(tmp_path / "sample0_repeat1_len9.npy", np.zeros((8, 22, 3), np.float32))
    with pytest.raises(ue.InputError, match=r"sample0_repeat1_len9\.npy.*8 frames.*len9"):
        ue.convert_momask(tmp_path)
    assert_refused(cli, tmp_path / "o.npz", "--from", "momask", tmp_path, words=("sample0_repeat1_len9.npy", "len9"))


def test_momask_wrong_layout(cli, tmp_path):
    np.save(tmp_path / "sample0_repeat0_len5.npy", np.zeros((1, 5, 22, 3), np.float32))
    assert_refused(cli, tmp_path / "o.npz", "--from", "momask", tmp_path, words=("sample0_repeat0_len5.npy", "(T, 22, 3)"))
    os.remove(tmp_path / "sample0_repeat0_len5.npy")
    np.save(tmp_path / "motion_0.npy", np.zeros((5, 22, 3), np.float32))
    assert_refused(cli, tmp_path / "o.npz", "--from", "momask", tmp_path, words=("motion_0.npy", "not a MoMask output name"))


# ------------------------------------------------------------------ HumanML3D
def write_hml(root, rng, motions, split="test"):
    """motions: {id: (T, [caption lines])}. Returns {id: (joints, vecs)}."""
    for sub in ("new_joints", "new_joint_vecs", "texts"):
        (root / sub).mkdir(parents=True, exist_ok=True)
    data = {}
    for mid, (t, lines) in motions.items():
        j, v = rand_joints(rng, t, 22, 3), rng.normal(size=(t, 263))
        np.save(root / "new_joints" / f"{mid}.npy", j)
        np.save(root / "new_joint_vecs" / f"{mid}.npy", v)
        (root / "texts" / f"{mid}.txt").write_text("\n".join(lines) + "\n")
        data[mid] = (j, v)
    (root / f"{split}.txt").write_text("\n".join(motions) + "\n")
    return data


WALK = "a person walks.#a/DET person/NOUN walk/VERB#0.0#0.0"
JUMP = "someone jumps.#someone/PRON jump/VERB#nan#nan"
SEG = "then waves.#then/ADV wave/VERB#0.5#3.0"   # frames 10..60: 50 frames
SHORT_SEG = "kicks.#kick/VERB#0.0#1.0"           # 20 frames: dropped


def test_humanml3d_selection_segments_and_texts(cli, tmp_path):
    rng = np.random.default_rng(3)
    data = write_hml(tmp_path, rng, {
        "000001": (80, [WALK, SEG, JUMP]),
        "000002": (39, [WALK]),            # too short
        "000003": (200, [WALK]),           # too long (T < 200 is kept)
        "000004": (40, [SHORT_SEG]),       # kept by length but no whole-motion caption
        "M000005": (199, [JUMP]),
    })
    with pytest.warns(UserWarning, match="2 ids dropped for their length, 1 without a whole-motion caption; "
                      "1 segment items kept, 1 segments dropped"):
        s = ue.convert_humanml3d(tmp_path)
    assert s["joints"].shape == (3, 199, 22, 3) and s["features"].shape == (3, 199, 263)
    np.testing.assert_array_equal(s["lengths"], [80, 50, 199])
    j1, v1 = data["000001"]
    np.testing.assert_array_equal(s["joints"][0, :80], j1)
    np.testing.assert_array_equal(s["joints"][1, :50], j1[10:60])
    np.testing.assert_allclose(s["features"][1, :50], v1[10:60].astype(np.float32))
    np.testing.assert_array_equal(s["joints"][2], data["M000005"][0])
    assert s["texts"].tolist() == [[WALK, JUMP], [SEG, ""], [JUMP, ""]]
    with pytest.warns(UserWarning, match="0 segment items kept"):
        plain = ue.convert_humanml3d(tmp_path, segments=False)
    assert plain["joints"].shape[0] == 2
    out = tmp_path / "gt.npz"
    r = run(cli, "convert", "--from", "humanml3d", tmp_path, "--split", "test", "--out", out)
    assert r.returncode == 0, r.stderr
    assert "3 items from 5 ids: 2 ids dropped for their length" in r.stdout
    back = ue.load_motion_set(out)
    np.testing.assert_array_equal(back["texts"], s["texts"])
    # the texts' HumanML3D tokens are what the evaluator reads
    assert [w for w, _ in ue.parse_caption_line(back["texts"][0][0])["tokens"]] == ["a", "person", "walk"]


def test_humanml3d_feature_length_mismatch(cli, tmp_path):
    write_hml(tmp_path, np.random.default_rng(4), {"000001": (50, [WALK])})
    np.save(tmp_path / "new_joint_vecs" / "000001.npy", np.zeros((49, 263)))
    with pytest.raises(ue.InputError, match=r"new_joint_vecs/000001\.npy.*49 frames.*new_joints/000001\.npy has 50"):
        ue.convert_humanml3d(tmp_path)
    assert_refused(cli, tmp_path / "o.npz", "--from", "humanml3d", tmp_path, words=("new_joint_vecs/000001.npy",))
    np.save(tmp_path / "new_joint_vecs" / "000001.npy", np.zeros((50, 251)))
    assert_refused(cli, tmp_path / "o.npz", "--from", "humanml3d", tmp_path, words=("new_joint_vecs/000001.npy", "263"))


@pytest.mark.parametrize("problem", ["missing_vecs", "missing_text", "bad_caption", "no_split", "all_dropped"])
def test_humanml3d_bad_inputs(cli, tmp_path, problem):
    write_hml(tmp_path, np.random.default_rng(5), {"000001": (50, [WALK]), "000002": (60, [JUMP])})
    words = ()
    if problem == "missing_vecs":
        os.remove(tmp_path / "new_joint_vecs" / "000002.npy")
        words = ("new_joint_vecs/000002.npy", "missing file")
    elif problem == "missing_text":
        os.remove(tmp_path / "texts" / "000001.txt")
        words = ("texts/000001.txt",)
    elif problem == "bad_caption":
        (tmp_path / "texts" / "000002.txt").write_text(WALK + "\na person runs#run/VERB#0.0\n")
        words = ("texts/000002.txt", "line 2")
    elif problem == "no_split":
        os.remove(tmp_path / "test.txt")
        words = ("test.txt",)
    else:
        words = ("no motion of the split",)
        assert_refused(cli, tmp_path / "o.npz", "--from", "humanml3d", tmp_path, "--min-frames", "100", words=words)
        return
    assert_refused(cli, tmp_path / "o.npz", "--from", "humanml3d", tmp_path, words=words)
    with pytest.raises(ue.InputError):
        ue.convert_humanml3d(tmp_path)


def test_humanml3d_real_vector(tmp_path, shared_testdata):
    """The real 012314 pair has the same T in new_joints and new_joint_vecs."""
    src = shared_testdata / "humanml3d"
    for sub, name in (("new_joints", "012314_new_joints.npy"), ("new_joint_vecs", "012314_new_joint_vecs.npy")):
        (tmp_path / sub).mkdir()
        (tmp_path / sub / "012314.npy").write_bytes((src / name).read_bytes())
    (tmp_path / "texts").mkdir()
    (tmp_path / "texts" / "012314.txt").write_text(WALK + "\n")
    (tmp_path / "test.txt").write_text("012314\n")
    s = ue.convert_humanml3d(tmp_path)
    np.testing.assert_array_equal(s["joints"][0], np.load(src / "012314_new_joints.npy").astype(np.float32))
    assert s["lengths"][0] == 170


# ------------------------------------------------------------------ MLD
def test_mld_folder(cli, tmp_path):
    rng = np.random.default_rng(6)
    a = rand_joints(rng, 7, 22, 3)
    b = rand_joints(rng, 3, 22, 3)
    np.save(tmp_path / "walk_len7_batch0_0.npy", a)
    np.save(tmp_path / "run_len3_batch0_1.npy", b)
    (tmp_path / "walk_len7_batch0_0.txt").write_text("a person walks")
    (tmp_path / "run_len3_batch0_1.txt").write_text("a person runs")
    s = ue.convert_mld(tmp_path)
    np.testing.assert_array_equal(s["lengths"], [3, 7])  # ordered by name: run_ < walk_
    np.testing.assert_array_equal(s["joints"][1], a)
    np.testing.assert_array_equal(s["joints"][0, :3], b)
    assert s["texts"].tolist() == [["a person runs"], ["a person walks"]]
    out = tmp_path / "mld.npz"
    assert run(cli, "convert", "--from", "mld", tmp_path, "--out", out).returncode == 0
    assert ue.load_motion_set(out)["fps"] == 20.0


def test_mld_wrong_layout(cli, tmp_path):
    np.save(tmp_path / "x.npy", np.zeros((1, 7, 22, 3), np.float32))
    with pytest.raises(ue.InputError, match=r"x\.npy.*\(T, 22, 3\)"):
        ue.convert_mld(tmp_path)
    assert_refused(cli, tmp_path / "o.npz", "--from", "mld", tmp_path, words=("x.npy", "(T, 22, 3)"))
    np.save(tmp_path / "x.npy", np.zeros((7, 24, 3), np.float32))
    assert_refused(cli, tmp_path / "o.npz", "--from", "mld", tmp_path, words=("x.npy", "(7, 24, 3)"))
    np.save(tmp_path / "x.npy", np.zeros((7, 22, 3), np.int64))
    assert_refused(cli, tmp_path / "o.npz", "--from", "mld", tmp_path, words=("x.npy", "dtype"))


# ------------------------------------------------------------------ OMOMO / CHOIS
def rot_z(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def hoi_sequence(t=6, seed=7, scale=1.0, **override):
    rng = np.random.default_rng(seed)
    d = dict(trans=rng.normal(0, 0.5, (t, 3)).astype(np.float32),
             root_orient=rng.normal(0, 0.5, (t, 3)).astype(np.float32),
             pose_body=rng.normal(0, 0.2, (t, 63)).astype(np.float32),
             obj_name="largebox", obj_rot=np.stack([rot_z(0.3 * f) for f in range(t)]).astype(np.float32),
             obj_trans=rng.normal(0, 1, (t, 3, 1)).astype(np.float32),
             obj_scale=np.full(t, scale, np.float32), betas=np.zeros((1, 16)), gender="male")
    d.update(override)
    for k in [k for k, v in d.items() if v is None]:
        del d[k]
    return d


def test_omomo_z_up_conversion(cli, tmp_path):
    d = hoi_sequence()
    np.savez(tmp_path / "seq_a.npz", **d)
    short = hoi_sequence(t=4, seed=8)
    np.save(tmp_path / "seq_b.npy", short)  # np.save of a dict, as OMOMO's processed data
    s = ue.convert_omomo_chois([tmp_path / "seq_a.npz", tmp_path / "seq_b.npy"])
    assert s["fps"] == 30.0 and s["joints"].shape == (2, 6, 22, 3)
    np.testing.assert_array_equal(s["lengths"], [6, 4])
    # joints = C (FK in the z-up world)
    zup = ue.smpl_joints_from_axis_angle(d["root_orient"], d["pose_body"], d["trans"])
    np.testing.assert_allclose(s["joints"][0], zup @ C.T, atol=1e-5)
    # a known point: (x, y, z) -> (x, z, -y)
    t0 = d["obj_trans"][0, :, 0]
    np.testing.assert_allclose(s["object_trans"][0, 0], [t0[0], t0[2], -t0[1]], atol=1e-6)
    # an object vertex lands where it did, rotated: object_rot' v + t' = C (R v + t)
    v = np.array([0.1, 0.2, 0.3])
    for f in range(6):
        world = C @ (d["obj_rot"][f] @ v + d["obj_trans"][f, :, 0])
        np.testing.assert_allclose(s["object_rot"][0, f] @ v + s["object_trans"][0, f], world, atol=1e-5)
    np.testing.assert_allclose(s["object_rot"][0, 2], C @ rot_z(0.6), atol=1e-6)
    np.testing.assert_array_equal(s["object_rot"][1, 4], np.eye(3))  # padding: identity
    assert s["object_name"].tolist() == ["largebox", "largebox"]
    # the stored SMPL parameters reproduce the stored joints
    again = ue.smpl_joints_from_axis_angle(s["root_orient"][0], s["body_pose"][0], s["root_trans"][0])
    np.testing.assert_allclose(again, s["joints"][0], atol=1e-5)
    np.testing.assert_array_equal(s["body_pose"][0], d["pose_body"])
    # the floor: z = 0 becomes y = 0
    flat = hoi_sequence(t=2, trans=np.zeros((2, 3), np.float32), root_orient=np.zeros((2, 3), np.float32),
                        pose_body=np.zeros((2, 63), np.float32))
    np.savez(tmp_path / "flat.npz", **flat)
    f = ue.convert_omomo_chois(tmp_path / "flat.npz")
    rest = np.asarray(ue.SMPL_NEUTRAL_REST_JOINTS).reshape(22, 3)
    np.testing.assert_allclose(f["joints"][0, 0], rest @ C.T, atol=1e-6)
    # CLI: .npz works, .npy (a pickle) is sent to Python
    out = tmp_path / "o.npz"
    r = run(cli, "convert", "--from", "omomo", tmp_path / "seq_a.npz", "--out", out)
    assert r.returncode == 0, r.stderr
    np.testing.assert_allclose(ue.load_motion_set(out)["joints"][0], s["joints"][0], atol=1e-6)
    assert_refused(cli, tmp_path / "o2.npz", "--from", "chois", tmp_path / "seq_b.npy",
                   words=("seq_b.npy", "convert_omomo_chois"))


def test_omomo_scale(cli, tmp_path):
    np.savez(tmp_path / "s.npz", **hoi_sequence(scale=1.5))
    with pytest.raises(ue.InputError, match=r"s\.npz: key 'obj_scale'.*fold"):
        ue.convert_omomo_chois(tmp_path / "s.npz")
    assert_refused(cli, tmp_path / "o.npz", "--from", "omomo", tmp_path / "s.npz", words=("obj_scale",))
    s = ue.convert_omomo_chois(tmp_path / "s.npz", fold_scale=True)
    np.testing.assert_allclose(s["object_rot"][0, 1], 1.5 * C @ rot_z(0.3), atol=1e-6)
    r = run(cli, "convert", "--from", "omomo", tmp_path / "s.npz", "--fold-object-scale", "--out", tmp_path / "o.npz")
    assert r.returncode == 0, r.stderr
    np.savez(tmp_path / "one.npz", **hoi_sequence(obj_scale=np.float32(1.0)))
    assert ue.convert_omomo_chois(tmp_path / "one.npz")["joints"].shape[0] == 1


@pytest.mark.parametrize("override, key, words", [
    (dict(pose_body=None), "pose_body", "missing required key"),
    (dict(pose_body=np.zeros((6, 69), np.float32)), "pose_body", "(T, 63)"),
    (dict(trans=np.zeros((5, 3), np.float32)), "root_orient", "T = 5"),
    (dict(obj_rot=None), "obj_rot", "together"),
    (dict(obj_trans=np.zeros((6, 4), np.float32)), "obj_trans", "(T, 3)"),
    (dict(obj_name=np.array([1.0])), "obj_name", "one string"),
    (dict(obj_scale=np.ones(3, np.float32)), "obj_scale", "(T,)"),
])
def test_omomo_wrong_layout(cli, tmp_path, override, key, words):
    np.savez(tmp_path / "bad.npz", **hoi_sequence(**override))
    with pytest.raises(ue.InputError) as e:
        ue.convert_omomo_chois(tmp_path / "bad.npz")
    msg = str(e.value)
    assert "bad.npz" in msg and f"'{key}'" in msg and words in msg, msg
    assert_refused(cli, tmp_path / "o.npz", "--from", "omomo", tmp_path / "bad.npz", words=("bad.npz", key))


def test_omomo_mixed_objects(tmp_path):
    np.savez(tmp_path / "a.npz", **hoi_sequence())
    np.savez(tmp_path / "b.npz", **hoi_sequence(obj_name=None, obj_rot=None, obj_trans=None, obj_scale=None))
    with pytest.raises(ue.InputError, match=r"b\.npz.*all sequences need one, or none"):
        ue.convert_omomo_chois(tmp_path)
    s = ue.convert_omomo_chois(tmp_path / "b.npz")
    assert "object_rot" not in s and "root_orient" in s


# ------------------------------------------------------------------ the verb
def test_convert_help_lists_every_adapter(cli):
    r = run(cli, "convert", "--help")
    assert r.returncode == 0
    for name in ("mdm", "t2m-gpt", "momask", "humanml3d", "mld", "omomo"):
        assert f"unihm-eval convert --from {name} " in r.stdout, name


def test_convert_refuses_options_and_adapters(cli, tmp_path):
    np.save(tmp_path / "a_pred.npy", np.zeros((1, 5, 22, 3), np.float32))
    assert run(cli, "convert", "--from", "nope", tmp_path, "--out", tmp_path / "o.npz").returncode == 2
    assert_refused(cli, tmp_path / "o.npz", "--from", "t2m-gpt", tmp_path, "--split", "val", words=("--split",))
    assert_refused(cli, tmp_path / "o.npz", "--from", "t2m-gpt", tmp_path, tmp_path, words=("one input",))
    assert_refused(cli, tmp_path / "o.npz", "--from", "mld", tmp_path, "--ik", words=("--ik",))
