"""Motion set files between numpy and unihm_eval: both directions, and the errors users see."""
import numpy as np
import pytest

import unihm_eval

N, T = 6, 40
TEXTS = np.array([
    ["a person walks forward", "someone strolls"],
    ["naïve café dance", "a person jumps"],
    ["人が歩いている", "跳ぶ"],
    ["🚶 walking emoji", ""],
    ["kick", "a kick with the right leg"],
    ["sit down", "sits on a chair"],
])


def make_arrays(seed=0):
    rng = np.random.default_rng(seed)
    joints = rng.standard_normal((N, T, 22, 3))  # float64: converted to float32 on load
    lengths = np.array([40, 33, 1, 20, 12, 40], dtype=np.int32)
    return joints, lengths


@pytest.mark.parametrize("writer", [np.savez, np.savez_compressed])
def test_numpy_written_file_loads(tmp_path, writer):
    joints, lengths = make_arrays()
    path = tmp_path / "gen.npz"
    writer(path, joints=joints, lengths=lengths, fps=20.0, texts=TEXTS, group=np.array([0, 0, 1, 1, 2, 2]),
           root_trans=joints[:, :, 0, :], object_name=np.array(["chair"] * N))
    d = unihm_eval.load_motion_set(str(path))
    assert set(d) == {"joints", "lengths", "fps", "texts", "group", "root_trans", "object_name"}
    assert d["joints"].dtype == np.float32 and d["joints"].shape == (N, T, 22, 3)
    np.testing.assert_array_equal(d["joints"], joints.astype(np.float32))
    assert d["lengths"].dtype == np.int64
    np.testing.assert_array_equal(d["lengths"], lengths)
    assert isinstance(d["fps"], float) and d["fps"] == 20.0
    assert d["texts"].dtype.kind == "U" and d["texts"].shape == (N, 2)
    assert d["texts"].tolist() == TEXTS.tolist()
    np.testing.assert_array_equal(d["group"], [0, 0, 1, 1, 2, 2])
    assert d["root_trans"].dtype == np.float64
    np.testing.assert_array_equal(d["root_trans"], joints[:, :, 0, :])
    assert d["object_name"].tolist() == ["chair"] * N


def test_pathlike_and_flat_texts(tmp_path):
    joints, lengths = make_arrays(1)
    path = tmp_path / "flat.npz"
    np.savez(path, joints=joints.astype(np.float32), lengths=lengths.astype(np.int64), fps=np.array([30]),
             texts=TEXTS[:, 0])
    d = unihm_eval.load_motion_set(path)
    assert d["fps"] == 30.0
    assert d["texts"].shape == (N,)
    assert d["texts"].tolist() == TEXTS[:, 0].tolist()
    assert "group" not in d


def test_saved_file_loads_in_numpy(tmp_path):
    joints, lengths = make_arrays(2)
    path = tmp_path / "ours.npz"
    features = np.arange(N * T * 263, dtype=np.float32).reshape(N, T, 263)
    unihm_eval.save_motion_set(str(path), joints, lengths, fps=29.97, texts=TEXTS, group=[0, 1, 2, 3, 4, 5],
                               features=features)
    with np.load(path) as z:
        assert sorted(z.files) == ["features", "fps", "group", "joints", "lengths", "texts"]
        assert z["joints"].dtype == np.float32
        np.testing.assert_array_equal(z["joints"], joints.astype(np.float32))
        assert z["lengths"].dtype == np.int64
        np.testing.assert_array_equal(z["lengths"], lengths)
        assert z["fps"].dtype == np.float64 and z["fps"].shape == () and z["fps"] == 29.97
        assert z["texts"].dtype.kind == "U" and z["texts"].tolist() == TEXTS.tolist()
        assert z["group"].dtype == np.int64
        np.testing.assert_array_equal(z["group"], np.arange(6))
        assert z["features"].dtype == np.float32
        np.testing.assert_array_equal(z["features"], features)
    again = unihm_eval.load_motion_set(str(path))
    np.testing.assert_array_equal(again["joints"], joints.astype(np.float32))
    assert again["fps"] == 29.97
    assert list(tmp_path.iterdir()) == [path]  # no temporary file left


def test_input_error_is_a_value_error():
    assert issubclass(unihm_eval.InputError, ValueError)


def write_and_expect(tmp_path, match, **arrays):
    path = tmp_path / "bad.npz"
    np.savez(path, **arrays)
    with pytest.raises(unihm_eval.InputError, match=match) as info:
        unihm_eval.load_motion_set(str(path))
    assert str(path) in str(info.value)
    return str(info.value)


def test_nan_in_sample_3(tmp_path):
    joints, lengths = make_arrays()
    joints[3, 7, 4, 1] = np.nan
    msg = write_and_expect(tmp_path, r"key 'joints', sample 3: non-finite value \(nan\) at frame 7, joint 4",
                           joints=joints, lengths=lengths, fps=20.0)
    assert "sample 3" in msg
    # The same NaN past the motion's length (20) is padding and is not checked.
    joints, lengths = make_arrays()
    joints[3, 25] = np.nan
    np.savez(tmp_path / "pad.npz", joints=joints, lengths=lengths, fps=20.0)
    assert unihm_eval.load_motion_set(str(tmp_path / "pad.npz"))["lengths"][3] == 20


def test_length_past_t(tmp_path):
    joints, lengths = make_arrays()
    lengths[4] = 500
    write_and_expect(tmp_path, r"key 'lengths', sample 4: length 500 outside \[1, T = 40\]",
                     joints=joints, lengths=lengths, fps=20.0)


def test_joints_with_19_joints(tmp_path):
    # 21 joints are KIT-ML's skeleton and valid (tests/test_kit_ml.py); 19 are nobody's
    joints, lengths = make_arrays()
    write_and_expect(tmp_path, r"key 'joints'.*expected \(N, T, 22, 3\) \(HumanML3D\) or \(N, T, 21, 3\) \(KIT-ML\), "
                     r"got \(6, 40, 19, 3\)", joints=joints[:, :, :19], lengths=lengths, fps=20.0)


def test_unknown_key_is_not_ignored(tmp_path):
    joints, lengths = make_arrays()
    write_and_expect(tmp_path, r"key 'joint': unknown key; the motion set schema allows: joints, lengths, fps",
                     joint=joints, lengths=lengths, fps=20.0)


def test_missing_and_bad_fps(tmp_path):
    joints, lengths = make_arrays()
    write_and_expect(tmp_path, r"key 'fps': missing required key", joints=joints, lengths=lengths)
    write_and_expect(tmp_path, r"key 'fps': must be a positive finite number", joints=joints, lengths=lengths,
                     fps=-5.0)


def test_object_texts_rejected(tmp_path):
    joints, lengths = make_arrays()
    texts = np.empty(N, dtype=object)
    texts[:] = [["a"], ["b", "c"], [], ["d"], ["e"], ["f"]]
    path = tmp_path / "obj.npz"
    np.savez(path, joints=joints, lengths=lengths, fps=20.0, texts=texts)
    with pytest.raises(unihm_eval.InputError, match=r"key 'texts'.*object"):
        unihm_eval.load_motion_set(str(path))


def test_truncated_npz(tmp_path):
    joints, lengths = make_arrays()
    path = tmp_path / "cut.npz"
    np.savez_compressed(path, joints=joints, lengths=lengths, fps=20.0)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(unihm_eval.InputError, match="cut.npz") as info:
        unihm_eval.load_motion_set(str(path))
    assert "zip" in str(info.value)


def test_missing_file(tmp_path):
    with pytest.raises(unihm_eval.InputError, match="not found"):
        unihm_eval.load_motion_set(str(tmp_path / "nothing.npz"))


def test_save_invalid_writes_nothing(tmp_path):
    joints, lengths = make_arrays()
    path = tmp_path / "out.npz"
    joints[3, 0, 0, 0] = np.inf
    with pytest.raises(unihm_eval.InputError, match=r"key 'joints', sample 3"):
        unihm_eval.save_motion_set(str(path), joints, lengths)
    joints, lengths = make_arrays()
    with pytest.raises(unihm_eval.InputError, match=r"key 'lengths', sample 0: length 0"):
        unihm_eval.save_motion_set(str(path), joints, np.zeros(N, dtype=np.int64))
    with pytest.raises(unihm_eval.InputError, match=r"key 'root_tran': unknown key"):
        unihm_eval.save_motion_set(str(path), joints, lengths, root_tran=joints[:, :, 0])
    with pytest.raises(unihm_eval.InputError, match=r"key 'texts'.*wrong shape"):
        unihm_eval.save_motion_set(str(path), joints, lengths, texts=["only one"])
    assert not path.exists()
    assert list(tmp_path.iterdir()) == []


def test_dict_joints_take_every_float_layout(tmp_path):
    """A dict's floating joints go straight to float32 (one copy); the values are numpy's cast."""
    joints, lengths = make_arrays(3)
    variants = {"float64": joints, "float32": joints.astype(np.float32), "float16": joints.astype(np.float16),
                "strided": np.asfortranarray(joints), "big-endian": joints.astype(">f4")}
    for name, j in variants.items():
        path = tmp_path / f"{name}.npz"
        unihm_eval.save_motion_set(str(path), joints=j, lengths=lengths, fps=20.0)
        got = unihm_eval.load_motion_set(str(path))["joints"]
        np.testing.assert_array_equal(got, np.asarray(j).astype(np.float32), err_msg=name)


def test_dict_joints_errors_are_the_files(tmp_path):
    joints, lengths = make_arrays(4)
    with pytest.raises(unihm_eval.InputError, match=r"key 'joints'.*float32 \(or float64\)"):
        unihm_eval.save_motion_set(str(tmp_path / "i.npz"), joints=(joints * 10).astype(np.int32), lengths=lengths)
    with pytest.raises(unihm_eval.InputError, match=r"key 'joints'.*got \(6, 40, 66\)"):
        unihm_eval.save_motion_set(str(tmp_path / "s.npz"), joints=joints.reshape(N, T, 66), lengths=lengths)
    joints[5, 5, 3, 0] = np.inf  # motion 5 has all 40 frames
    with pytest.raises(unihm_eval.InputError, match=r"key 'joints', sample 5: non-finite value \(inf\) at frame 5"):
        unihm_eval.save_motion_set(str(tmp_path / "f.npz"), joints=joints, lengths=lengths)
    with pytest.raises(unihm_eval.InputError, match=r"key 'joints': missing required key"):
        unihm_eval.score({"lengths": lengths, "fps": 20.0}, [], features="kinetic")
    assert not list(tmp_path.iterdir())  # nothing written
