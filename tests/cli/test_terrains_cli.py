import yaml

from allibot_cli.config import builtin_terrain_names, load_terrain


def test_lists_all_five_with_descriptions(cli):
    proc = cli("terrains")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    names = [ln.split()[0] for ln in lines]
    for expected in ("flat-low-friction", "flat-high-friction", "slope+5", "slope-5", "swim"):
        assert expected in names
    assert all(len(ln.split()) > 3 for ln in lines)  # each has a description


def test_show_prints_resolved_config_that_reloads(cli, tmp_path):
    proc = cli("terrains", "show", "swim")
    assert proc.returncode == 0, proc.stderr
    data = yaml.safe_load(proc.stdout)
    assert (
        data["surface"]["water"]["drag_lateral_n_s_m2"]
        > data["surface"]["water"]["drag_axial_n_s_m2"]
    )
    # The resolved form is itself a valid terrain file.
    path = tmp_path / "copy.yaml"
    path.write_text(proc.stdout)
    assert load_terrain(str(path)) == load_terrain("swim")


def test_defaults_of_the_paper():
    for name in builtin_terrain_names():
        t = load_terrain(name)
        assert t.evaluation.repeats == 3
        assert (t.optimiser.budget, t.optimiser.seed_points, t.optimiser.sampler) == (15, 3, "gp")
        assert t.course.distance_m == 1.0 and t.course.acceptance_radius_m == 0.2
        tuned = set(t.search_space.tuned)
        assert tuned == ({"A_B", "T"} if t.is_swimming else {"A_K", "A_B", "T"})


def test_gait_plot(cli, tmp_path):
    proc = cli(
        "gait",
        "--terrain",
        "flat-high-friction",
        "--set",
        "A_K=30",
        "--set",
        "A_B=25",
        "--set",
        "T=3",
        "--plot",
        "gait.png",
    )
    assert proc.returncode == 0, proc.stderr
    png = (tmp_path / "gait.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20_000
