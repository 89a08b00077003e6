"""What a run compiles before its first job: one build per distinct NLP setup and mode of its jobs."""
import copy

from conftest import CONFIG, REPO
from exobalance import prebuild

TABLES = {name: str(REPO / CONFIG["tables"][name]) for name in
          ("links", "joint_ranges", "dh_joint_map", "foot_and_gait", "lla_actuator", "lla_joint_map",
           "gear_ratio_data", "passive_torque")}


def _bsb_job(rule: str, setup: dict, **wildcards) -> dict:
    return {"rule": rule, "params": {"setup": setup}, "input": {**TABLES, "grid": "results/workspace/grid.parquet"},
            "wildcards": wildcards}


def test_each_distinct_nlp_setup_and_mode_is_built_once_and_the_walker_for_the_gaits():
    setup = {"model": CONFIG["model"], "physics": CONFIG["physics"], "bsb": copy.deepcopy(CONFIG["bsb"]),
             "actuator": {"gear_ratio_degree": CONFIG["actuator"]["gear_ratio_degree"]},
             "workspace": {"max_heel_up_deg": CONFIG["workspace"]["max_heel_up_deg"]}}
    finer = copy.deepcopy(setup)
    finer["bsb"]["sweep_mesh"] = {**setup["bsb"]["sweep_mesh"], "intervals": 20}  # a mesh: the same functions
    looser = copy.deepcopy(setup)
    looser["bsb"]["friction_coefficient"] = 1.2  # a study variant: functions of its own
    shaping = {"rule": "shaping_gaits", "params": CONFIG["shaping"], "wildcards": {},
               "input": {name: str(REPO / CONFIG["tables"][name]) for name in ("es_biped_body", "es_human_impedance")}}
    jobs = [_bsb_job("bsb", setup, mode="single", direction="forward"),
            _bsb_job("bsb", setup, mode="single", direction="backward"),
            _bsb_job("bsb_refine", finer, mode="single", direction="forward"),
            _bsb_job("study_bsb", looser, mode="single", direction="forward"),
            {"rule": "model", "params": {}, "input": {}, "wildcards": {}}, shaping, shaping]
    assert prebuild.compile_jobs(jobs) == ["the single contact NLP of bsb", "the single contact NLP of study_bsb",
                                           "the walker"]


def test_a_convergence_points_job_builds_its_points_mode():
    setup = {"bsb": {"convergence": {"points": [{"mode": "single"}, {"mode": "double"}]}}}
    assert prebuild.nlp_modes(setup, {"point": "1"}) == ["double"]
    assert prebuild.nlp_modes(setup, {"mode": "single", "direction": "forward"}) == ["single"]
