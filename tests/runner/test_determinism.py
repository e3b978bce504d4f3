from benchmark.results import load_result
from benchmark.runner import plan
from benchmark.runner.loop import run


def test_training_is_deterministic_given_its_seed(tmp_path, timeless):
    (spec,) = plan("smoke", ["toy"], ["bc"], seeds=[0])
    a = load_result(run(spec, tmp_path / "a", tmp_path / "wa", threads=1))
    b = load_result(run(spec, tmp_path / "b", tmp_path / "wb", threads=1))
    assert timeless(a) == timeless(b)
    assert a.checkpoints[-1].train["actor/bc_mse"] > 0
    (other,) = plan("smoke", ["toy"], ["bc"], seeds=[1])
    c = load_result(run(other, tmp_path / "c", tmp_path / "wc", threads=1))
    assert c.checkpoints[0].train != a.checkpoints[0].train
