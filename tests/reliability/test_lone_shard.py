"""A single shard verified without its manifest is held against the committed reference (issue 47).

Before, a lone ``.mcap`` was "ok" whenever it parsed: a readable shard with other content passed.
Fault injected: a valid shard of the dataset, under its own name, holding the wrong episodes.
"""

import shutil

from benchmark.data import dataset_dir, get_spec, verify
from benchmark.data.generation import ShardPlan, _make_shard, plan_shards


def test_a_lone_shard_is_checked_against_the_reference_manifest(tmp_path):
    folder = dataset_dir("toy/reach-v1")  # present: the session fixture fetched it
    same = tmp_path / "shard-g00-0000.mcap"
    shutil.copyfile(folder / "shard-g00-0000.mcap", same)
    report = verify(same)
    assert report.ok and any("byte-identical to toy/reach-v1's committed reference" in n
                             for n in report.notes)
    # A whole, readable shard of this dataset under this name, with other episodes in it (the
    # next shard's slice of the group): it parses and names itself rightly, only its bytes lie.
    first, second = plan_shards(get_spec("toy/reach-v1"))[:2]
    forged = ShardPlan(first.group, first.index, second.start, second.stop)
    (tmp_path / "forged").mkdir()
    _make_shard("toy/reach-v1", forged, str(tmp_path / "forged"))
    report = verify(tmp_path / "forged" / first.name)
    assert not report.ok
    assert any("differs from toy/reach-v1's committed reference" in p for p in report.problems)
