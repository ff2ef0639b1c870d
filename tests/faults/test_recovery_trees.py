"""The pipeline trees' recovery (docs/faults.md, "How the tree recovers"): a lost target is searched for,
and a grasp that slipped is retried with a firmer grip; every pipeline tree has the same recovery."""

from __future__ import annotations

from pathlib import Path

import pytest

from capermoma_bt.framework.model import NodeModel
from capermoma_bt.framework.runner import run_tree
from capermoma_bt.framework.skill import InputPort, OutputPort, Skill, Status
from capermoma_bt.framework.treefile import load_tree
from capermoma_bt.testing import catalog_with, clock_context, load_tree_text

TREES = Path(__file__).resolve().parents[2] / "trees"
PIPELINES = (
    "capermoma.xml",
    "capermoma.yaml",
    "capermoma_no_gaze.xml",
    "capermoma_no_reachability.xml",
    "capermoma_utility.xml",
    "grasp_only.xml",
    "grasp_only_no_reachability.xml",
)


def _walk(node: NodeModel):
    yield node
    for child in node.children:
        yield from _walk(child)


def _named(doc, tree: str, name: str) -> NodeModel:
    found = [n for n in _walk(doc.trees[tree].root) if n.name == name]
    assert len(found) == 1, (tree, name, len(found))
    return found[0]


@pytest.mark.parametrize("name", PIPELINES)
def test_remap_searches_for_a_lost_target_then_maps_it_where_it_lies(name):
    doc = load_tree(TREES / name)
    fallback = _named(doc, "Remap", "RemapOrSearch")
    assert fallback.id == "Fallback"
    first, then = fallback.children
    assert (first.id, first.params["ID"], first.params["reset"]) == ("SubTree", "ApproachAndMap", "true")
    assert then.id == "Sequence"
    search, found = then.children
    assert search.id == "SearchTarget" and search.params["target_point"] == "{target_point}"
    # found again: the search forgot the old map and holds the new lock, so the map is not reset again
    assert (found.id, found.name) == ("Fallback", "MapFoundOrHere")
    remap, here = found.children
    assert (remap.params["ID"], remap.params["reset"], remap.params["target_point"]) == (
        "ApproachAndMap",
        "false",
        "{target_point}",
    )
    # no approach goal free around where it lies: map it from where the search stands
    assert (here.id, here.params["reset"], here.params["target_cloud"]) == ("MapObject", "false", "{target_cloud}")


@pytest.mark.parametrize("name", PIPELINES)
def test_a_failed_remap_is_tried_again_before_the_recovery_gives_up(name):
    doc = load_tree(TREES / name)
    retry = _named(doc, "GraspWithRecovery", "RemapUntilMapped")
    assert (retry.id, retry.params["num_attempts"]) == ("RetryUntilSuccessful", "3")
    (remap,) = retry.children
    assert (remap.id, remap.name, remap.params["ID"]) == ("SubTree", "RemapAll", "Remap")
    assert _named(doc, "GraspWithRecovery", "RemapWhenExhausted").children[1] is retry


@pytest.mark.parametrize("name", PIPELINES)
def test_grasp_attempts_share_one_grip_force_that_a_slip_raises(name):
    doc = load_tree(TREES / name)
    assert _named(doc, "GraspWithRecovery", "GraspObject").params["force"] == "{grip_force}"
    assert _named(doc, "GraspWithRecovery", "GripForce").params["code"] == "grip_force := 12.0"
    recover = _named(doc, "GraspWithRecovery", "Recover")
    ids = [c.name for c in recover.children]
    assert ids.index("NoteFailure") < ids.index("FirmerAfterSlip") < ids.index("GripLimit") < ids.index("ByCause")
    # 4 attempts, then re-map (search) and 4 more, three times: a grasp from the floor may need them
    assert _named(doc, "GraspWithRecovery", "RemapWhenExhausted").params["number_of_retries"] == "3"


class FlakyGrasp(Skill):
    """Misses on its first attempt, slips while the force is under ``holds_at`` N (records every force it got)."""

    ports = (
        InputPort("force", float, default=12.0, description="closing force, N"),
        OutputPort("failure", str, description="why it failed"),
    )
    forces: list[float] = []
    holds_at = 20.0

    def step(self) -> Status:
        force = self.read("force")
        FlakyGrasp.forces.append(force)
        if len(FlakyGrasp.forces) == 1:
            self.write("failure", "missed")
            return self.fail("missed")
        if force < FlakyGrasp.holds_at:
            self.write("failure", "slipped")
            return self.fail("slipped")
        self.write("failure", "")
        return Status.SUCCESS


@pytest.mark.parametrize(
    ("holds_at", "forces"),
    [
        # missed: the same grip again; slipped: firmer from then on
        (20.0, [12.0, 12.0, 30.0]),
        # slipped at 30 N too: the gripper's limit, and there it stays
        (35.0, [12.0, 12.0, 30.0, 40.0]),
        (45.0, [12.0, 12.0, 30.0, 40.0, 40.0]),
    ],
)
def test_the_shipped_scripts_keep_the_force_after_a_miss_and_raise_it_after_a_slip(tmp_path, holds_at, forces):
    doc = load_tree(TREES / "capermoma.xml")
    init = _named(doc, "GraspWithRecovery", "GripForce").params["code"]
    firmer, limit = (
        _named(doc, "GraspWithRecovery", n).params["code"].replace("'", "&apos;").replace(">", "&gt;")
        for n in ("FirmerAfterSlip", "GripLimit")
    )
    body = f"""
    <Sequence>
      <Script code="{init}"/>
      <RetryUntilSuccessful num_attempts="5">
        <Fallback>
          <FlakyGrasp force="{{grip_force}}" failure="{{failure}}"/>
          <ForceFailure><Sequence><Script code="{firmer}"/><Script code="{limit}"/></Sequence></ForceFailure>
        </Fallback>
      </RetryUntilSuccessful>
    </Sequence>"""
    FlakyGrasp.forces = []
    FlakyGrasp.holds_at = holds_at
    context, clock = clock_context()
    snippet = load_tree_text(tmp_path, body, wrap=True)
    result = run_tree(
        snippet,
        context,
        clock,
        catalog=catalog_with({"FlakyGrasp": FlakyGrasp}),
        skills={"FlakyGrasp": FlakyGrasp},
        viz="none",
        max_sim_time=10.0,
    )
    assert result.outcome == ("SUCCESS" if holds_at <= 40.0 else "FAILURE")
    assert FlakyGrasp.forces == forces


@pytest.mark.parametrize("name", PIPELINES)
def test_no_grasp_from_the_first_view_remaps_up_to_three_times(name):
    doc = load_tree(TREES / name)
    fallback = _named(doc, "GraspWithRecovery", "GraspsOrRemap")
    synth, retry = fallback.children
    assert synth.id == "SynthesizeGrasps"
    assert (retry.id, retry.name, retry.params["num_attempts"]) == ("RetryUntilSuccessful", "RemapForGraspsAgain", "3")
    (remap,) = retry.children
    assert (remap.name, remap.params["ID"]) == ("RemapForGrasps", "Remap")


def _flat(node: NodeModel, path: str = ""):
    here = f"{path}/{node.name or node.id}"
    yield here, node.id, sorted((k, str(v)) for k, v in node.params.items())
    for child in node.children:
        yield from _flat(child, here)


def test_the_yaml_twin_has_the_same_recovery_node_for_node():
    xml, yaml = load_tree(TREES / "capermoma.xml"), load_tree(TREES / "capermoma.yaml")
    for tree in ("GraspWithRecovery", "Remap", "ApproachAndMap", "CaPerMoMa"):
        assert list(_flat(xml.trees[tree].root)) == list(_flat(yaml.trees[tree].root)), tree


@pytest.mark.parametrize("name", ("capermoma.xml", "capermoma.yaml"))
def test_a_target_lost_on_the_first_approach_is_searched_for(name):
    # hidden behind the clutter from the approach goal (MapObject's target_lost): search, then map it
    doc = load_tree(TREES / name)
    fallback = _named(doc, "CaPerMoMa", "MapOrSearch")
    assert fallback.id == "Fallback"
    first, then = fallback.children
    assert (first.id, first.params["ID"], first.params["reset"]) == ("SubTree", "ApproachAndMap", "false")
    search, found = then.children
    assert search.id == "SearchTarget" and search.params["target_point"] == "{target_point}"
    assert [c.id for c in found.children] == ["SubTree", "MapObject"]
