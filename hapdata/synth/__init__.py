"""hapdata.synth: synthetic scenario episodes with an expert planner on the social cost.

``generate_dataset(out_dir, n, seed=S, config=SynthConfig(...))`` writes ``n`` episodes
(MCAP, the same format as ingested ones) in parallel; ``generate_episode(config, seed, i)``
makes one. Scenes come from ROS map_server maps (:func:`load_map`) or procedural worlds
(:func:`procedural_map`); obstacles reach the grid as simulated laser points
(:func:`cast_laser`); the expert is one of the plan stage's planners, RRT* or the optimal
grid planner (:class:`hapdata.plan.GridPlannerConfig`, re-exported here), on
:mod:`hapdata.social`'s cost. Recipes (:func:`load_synth_recipe`) build whole datasets with
their split; :func:`write_contact_sheet` previews episodes. See docs/synth.md.
"""

from hapdata.plan import (
    GridPlannerConfig,  # kept here: docs named it hapdata.synth's before it moved
)
from hapdata.synth.config import EXPERTS, PeopleConfig, SynthConfig
from hapdata.synth.expert import ExpertPath, expert_path, planning_problem
from hapdata.synth.generate import (
    CONFIG_FILE,
    EpisodeSummary,
    SynthJob,
    SynthReport,
    episode_id,
    episode_rng,
    generate_dataset,
    generate_episode,
    resolve_maps,
)
from hapdata.synth.maps import OccupancyMap, load_map, parse_map_yaml
from hapdata.synth.preview import contact_sheet, preview_indices, write_contact_sheet
from hapdata.synth.procedural import PROCEDURAL_KINDS, procedural_map
from hapdata.synth.raycast import LaserConfig, cast_laser
from hapdata.synth.recipe import (
    RecipeBuild,
    SynthRecipe,
    build_recipe,
    load_synth_recipe,
    recipe_split,
)
from hapdata.synth.sampler import Scenario, World, prepare_world, sample_scenario
from hapdata.synth.window import window_masks

__all__ = [
    "CONFIG_FILE",
    "EXPERTS",
    "PROCEDURAL_KINDS",
    "EpisodeSummary",
    "ExpertPath",
    "GridPlannerConfig",
    "LaserConfig",
    "OccupancyMap",
    "PeopleConfig",
    "RecipeBuild",
    "Scenario",
    "SynthConfig",
    "SynthJob",
    "SynthRecipe",
    "SynthReport",
    "World",
    "build_recipe",
    "cast_laser",
    "contact_sheet",
    "episode_id",
    "episode_rng",
    "expert_path",
    "generate_dataset",
    "generate_episode",
    "load_map",
    "load_synth_recipe",
    "parse_map_yaml",
    "planning_problem",
    "prepare_world",
    "preview_indices",
    "procedural_map",
    "recipe_split",
    "resolve_maps",
    "sample_scenario",
    "window_masks",
    "write_contact_sheet",
]
