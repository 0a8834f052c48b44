import yaml

from allibot_cli.bench.apply import recommended_terrain_text, write_recommendation
from allibot_cli.config.loading import load_terrain, terrain_text


def test_copy_keeps_the_file_and_sets_budget_and_seed_points(tmp_path):
    name = "flat-high-friction"
    path = write_recommendation(name, tmp_path / "bench.yaml", budget=20, seed_points=4)
    copy, original = load_terrain(str(path)), load_terrain(name)
    assert (copy.optimiser.budget, copy.optimiser.seed_points) == (20, 4)
    assert copy.model_copy(update={"optimiser": original.optimiser}) == original
    lines = path.read_text().splitlines()
    # Only the two values change; every other line, comments included, is the original's.
    changed = [
        (a, b) for a, b in zip(terrain_text(name).splitlines(), lines[1:], strict=True) if a != b
    ]
    assert [b.split("#")[0].strip() for _, b in changed] == ["budget: 20", "seed_points: 4"]
    assert all("# K_" in b for _, b in changed)


def test_flow_style_and_missing_keys(tmp_path):
    data = yaml.safe_load(terrain_text("flat-high-friction"))
    data["optimiser"] = {"budget": 15, "seed_points": 3}
    flow = yaml.safe_dump(data, sort_keys=False, default_flow_style=None)
    out = recommended_terrain_text(flow, "x.yaml", 30, 5)
    assert yaml.safe_load(out)["optimiser"] == {"budget": 30, "seed_points": 5}
    del data["optimiser"]
    bare = yaml.safe_dump(data, sort_keys=False)
    (tmp_path / "bare.yaml").write_text(recommended_terrain_text(bare, "bare.yaml", 12, 4))
    terrain = load_terrain(str(tmp_path / "bare.yaml"))
    assert (terrain.optimiser.budget, terrain.optimiser.seed_points) == (12, 4)
