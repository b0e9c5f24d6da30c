"""PPF-Tracker's settings: :class:`TrackerConfig` (everything it does per frame that is not
learned), the settings each dataset changes (:data:`DATASET_SETTINGS`, with the validation
figures they were chosen on) and the ``NAME=VALUE`` overrides of ``evaluate --settings``."""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

from ppf_tracker.keyframes import KeyframeConfig
from ppf_tracker.refine import RefineConfig
from ppf_tracker.relocalise import RelocaliseConfig
from ppf_tracker.voting import VoteConfig


@dataclass(frozen=True)
class TrackerConfig:
    """Everything PPF-Tracker does per frame that is not learned.

    Attributes:
        points: points kept per frame for the encoder.
        refine_points: points of the full cloud used by the refinement and the part models.
        align_iterations: ICP iterations that register each part's model before the refinement.
        align_gate_deg: an ICP registration that turns the part by more than this from where
            it started is not used (the refinement starts from the previous estimate): a thin or
            small part spins about its long axis under ICP (measured on eyeglass temples: ICP
            starts 30-150 degrees off). On the 20 PM-Videos validation videos 20 degrees lowered
            the mean rotation error from 6.7 to 5.8 (stride 1) and 12.3 to 7.0 degrees
            (stride 4), with the kinematic sigma at 1 cm.
        remove_support: drop the support plane's points from every frame (``support.py``)
            where the plane holds at least ``remove_min_share`` of the points outside every
            part's box (a lower share may be a part's own face).
        level_root: turn the root part's pose by the least rotation that puts its up axis
            along the support plane's normal (an object stands upright on its support; the
            turn about the vertical and the position stay): ``first`` the initial pose at
            frame 0, ``every`` also the previous estimate at the start of every frame. The
            root's initial tilt is otherwise kept for the whole video: its model is built at
            that pose and the root-motion prior holds it there.
        level_min_share: the plane ``level_root`` uses must hold this share of the points
            outside every part's box: a wrong plane here costs a tilt, not a part's points.
        restart_from_votes: also refine from the votes and keep the result of lower energy (on
            those videos: better means at stride 4, more lost parts at stride 1; off).
        takeover_deg, takeover_frames: a part whose vote has been more than ``takeover_deg``
            degrees (rotation) from its refined pose for ``takeover_frames`` frames in a row,
            the same way each time (the offset between vote and refined pose moved by less
            than half of ``takeover_deg`` from one frame to the next), is taken to be lost: its
            pose becomes the vote (only that part moves; the joints bring its neighbours along
            in the next frames' refinements), its model is rebuilt from the frame's
            observation at that pose and the frame is its keyframe (None: off). The
            refinement alone cannot leave a wrong pose once the part's model has been fused
            there: the geometry then agrees with the wrong pose and the vote's Cauchy weight
            discounts a far vote. A vote that breaks a joint of the part (with its neighbours
            where they are, a joint point more than ``takeover_joint_m`` off, root mean square)
            is not taken: a drawer's steady wrong vote turns it in its cabinet. Off: with the
            vote's wider Cauchy weight it changed little (docs/PPF_TRACKER.md).
        pairs_per_part: point pairs voted per part and frame.
        min_part_points: a part with fewer assigned points keeps its previous pose.
        model_points: at most this many points of one observation in a part model (the first
            model, and every replaced one).
        model_update: what a new keyframe does to the part's model: ``replace`` (its
            observation becomes the model) or ``fuse`` (the observation's points farther than
            ``fuse_spacing`` times the observation's mean point spacing from the model are
            added, up to ``fused_points`` in all; the model's old points stay where they are).
        fuse_spacing, fused_points: see ``model_update``.
        segment_sigma_m, segment_max_m: the geometric prior of the point assignment, metres.
        segment_outliers: a point may be no part's (``segmentation.assign_points``): a crop
            grown around the object's mask holds support and clutter (a tenth to a fifth of
            a robot frame's points, up to two fifths of a small ReArt object's), which otherwise go
            to some part, its votes, its refinement and its model.
        box_prior_sliding: in the point assignment a prismatic child part (a drawer) is as near
            to a point as the nearer of its posed model and its posed box (the tracked
            extents). Its model holds only the surface seen at its keyframes (a closed
            drawer's: a patch of its front), so the rest of the drawer, coming into view as it
            opens, lies centimetres from the model and went to the cabinet beside it, leaving
            the drawer too few points to vote or register (docs/PPF_TRACKER.md has the
            validation figures).
        sliding_keyframes: the keyframe rule of the prismatic child parts (drawers, a cutter's
            blade): ``none`` (every tracked frame is one of theirs, so each frame's new surface
            is fused into their models), ``fixed``, ``dynamic``, or None (``keyframes.mode``,
            as every other part). Under the dynamic rule a part takes a keyframe only when its
            model already explains what is seen of it (the energy below ``keyframes.phi_m``). A
            drawer's first model holds what the camera saw of it at frame 0: a patch of its
            front, or nothing when it is closed (an empty model takes its first frame with
            enough points, ``_update_keyframes``, and is a patch then). As it opens, its sides
            and top come into view, lie off the model and keep the energy high, so its model
            never grows and the registration and the refinement have only that patch to fit.
            The keyframe ablations' rules apply to every part (``baselines/ppf.py``).
            docs/PPF_TRACKER.md has the validation figures.
        extent_momentum: weight of the previous extents in their running average.
        velocity: each child part (one that is some joint's child) starts the frame from its
            last estimate moved on by this fraction of its last frame-to-frame motion, in its
            own frame (0: from the last estimate). The segmentation, the vote windows and the
            refinement all start there, so a drawer sliding 1 cm per frame or a temple folding
            is followed instead of left behind (docs/PPF_TRACKER.md has the validation
            figures); 1.0 overshot on noisy estimates (drawers 24-30 cm off).
        correspondence_m_per_s: a model point's match (the ICP registration's and the
            refinement's) may lie up to this speed times the time since the previous tracked
            frame away, where that is farther than ``refine.max_correspondence_m`` (None: that
            limit always). At 15 frames per second with every frame tracked the fixed 3 cm
            holds (0.2 m/s reaches 1.3 cm); with every fourth frame tracked a part moves four
            times as far between two tracked frames, and the limit is 5.3 cm. Chosen on
            validation videos at stride 4 (a fixed 5 cm made stride 1 worse);
            docs/PPF_TRACKER.md has the figures.
        max_slide_m_per_s: a prismatic child part (a drawer) slides at most this fast along its
            joint: where the refined pose has it moved farther in its parent's frame since the
            previous tracked frame than this speed times the time between the two, it is moved
            back along its own motion to that distance (``kinematics.limit_slides``; None: no
            limit). Not at the first tracked frame, whose move from frame 0 is the correction
            of the initial state's error, not a motion. The drawers of PM-Videos' held-out train
            instances slide at most 0.3 m/s (2 cm per frame at 15 frames per second; their
            videos in the stores of seeds 0 and 3), so a larger step is the tracker's error:
            a drawer with a handful of points whose first vote lands centimetres off, carried on
            by the prediction (``velocity``). The ICP registration of such a part that moves it
            farther than that is not used either (as one that turns a part past
            ``align_gate_deg``). docs/PPF_TRACKER.md has the validation figures.
        front_quantile, front_margin_m, front_lateral_m: after the refinement, each prismatic
            child part (a drawer) is slid along its joint so that its box (its frame-0 extents)
            has its front on its assigned points (``kinematics.place_slide_fronts``; None:
            off): out to where the ``front_quantile`` of them lies, where that is beyond its
            front, or in to ``front_margin_m`` beyond them, where they lie farther behind
            it; only points within ``front_lateral_m`` of its box across the slide count. A
            drawer whose model began empty (closed at frame 0) or was fused at a lagging
            estimate is otherwise held by its own geometry while it opens or closes (on for
            PM-Videos; docs/PPF_TRACKER.md has the validation figures).
        reanchor_frames: after this many tracked frames, each part's frame is moved to the
            median of its centre votes over those frames, expressed in the part's own frame
            (0: never). A part model built from observations carries the initial pose's
            translation error for the whole video (the geometry fits best where the model was
            built); the category-level centre votes do not. The model, the joint points and
            every pose of the part move with the frame, so the geometry fits as before.
        vote_sigma_from_validation: the vote sigma is the network's validation rotation error
            where that is below ``refine.vote_sigma_deg`` (:meth:`for_network`).
        vote, refine, keyframes, relocalise: the sub-configurations (``relocalise.py``: a
            child part is searched along its whole joint against the depth image).
        threads: torch threads (1: the harness runs one tracker per worker process).
        seed: seeds the point and pair sampling (re-seeded at every reset).
    """

    points: int = 512
    refine_points: int = 1536
    align_iterations: int = 30
    align_gate_deg: float = 20.0
    restart_from_votes: bool = False
    takeover_deg: float | None = None
    takeover_frames: int = 5
    takeover_joint_m: float = 0.01
    remove_support: bool = False
    remove_min_share: float = 0.5
    level_root: Literal["off", "first", "every"] = "off"
    level_min_share: float = 0.3
    pairs_per_part: int = 256
    min_part_points: int = 12
    model_points: int = 1500
    model_update: Literal["replace", "fuse"] = "fuse"
    fuse_spacing: float = 2.0
    fused_points: int = 4000
    segment_sigma_m: float = 0.01
    segment_max_m: float = 0.05
    segment_outliers: bool = False
    box_prior_sliding: bool = True
    sliding_keyframes: Literal["none", "fixed", "dynamic"] | None = "none"
    extent_momentum: float = 0.9
    velocity: float = 0.5
    correspondence_m_per_s: float | None = 0.2
    max_slide_m_per_s: float | None = 0.3
    front_quantile: float | None = 0.9
    front_margin_m: float = 0.06
    front_lateral_m: float = 0.01
    reanchor_frames: int = 0
    vote_sigma_from_validation: bool = True
    vote: VoteConfig = field(default_factory=VoteConfig)
    refine: RefineConfig = field(default_factory=RefineConfig)
    keyframes: KeyframeConfig = field(default_factory=KeyframeConfig)
    relocalise: RelocaliseConfig = field(default_factory=RelocaliseConfig)
    threads: int = 1
    seed: int = 0

    def for_dataset(self, dataset: str) -> TrackerConfig:
        """A copy with the dataset's own settings (:data:`DATASET_SETTINGS`) applied."""
        changes = DATASET_SETTINGS.get(dataset, {})
        refine = dataclasses.replace(self.refine, **changes.get("refine", {}))
        relocalise = dataclasses.replace(self.relocalise, **changes.get("relocalise", {}))
        keyframes = dataclasses.replace(self.keyframes, **changes.get("keyframes", {}))
        return dataclasses.replace(
            self,
            refine=refine,
            relocalise=relocalise,
            keyframes=keyframes,
            **changes.get("tracker", {}),
        )

    def with_settings(self, settings: Mapping[str, Any]) -> TrackerConfig:
        """A copy with fields set by dotted name: ``{"velocity": 0.7,
        "refine.joint_motion_deg_per_s": 30.0}`` (a group's field as ``group.field``).

        A value takes the field's kind: a number where the field holds a number (an int field
        only a whole number), a list where it holds a tuple; ``None`` where the field may be
        None (its default or its type says so).

        Raises:
            ValueError: an unknown name (the known ones listed), a whole group, or a value of
                the wrong kind; one sentence.
        """
        out = self
        for name, value in settings.items():
            out = _set_field(out, name.split("."), value, name)
        return out

    def for_network(self, validation_rotation_deg: float | None) -> TrackerConfig:
        """A copy whose vote sigma (``refine.vote_sigma_deg``) is the network's rotation error
        on its validation frames where that is smaller (with ``vote_sigma_from_validation``):
        a network measured to vote 1.1 degrees off gets a vote term that much tighter.

        Chosen on PM-Videos' validation videos: laptops, scissors and dishwashers (sigma 1.61,
        1.12 and 2.67 with the committed checkpoints) came down at stride 1; weaker votes where
        the error is larger made ReArt-Videos worse (docs/PPF_TRACKER.md has the figures).
        """
        if not self.vote_sigma_from_validation or validation_rotation_deg is None:
            return self
        if not 0 < validation_rotation_deg < self.refine.vote_sigma_deg:
            return self
        refine = dataclasses.replace(self.refine, vote_sigma_deg=validation_rotation_deg)
        return dataclasses.replace(self, refine=refine)

    def with_keyframes(self, **changes) -> TrackerConfig:
        """A copy with keyframe settings changed (for the ablations)."""
        return dataclasses.replace(self, keyframes=dataclasses.replace(self.keyframes, **changes))

    def keyframes_of(self, sliding: bool) -> KeyframeConfig:
        """The keyframe settings of a part: ``sliding``, a prismatic child part."""
        if sliding and self.sliding_keyframes is not None:
            return dataclasses.replace(self.keyframes, mode=self.sliding_keyframes)
        return self.keyframes


def _set_field(config: Any, path: list[str], value: Any, name: str) -> Any:
    """``config`` (a frozen dataclass) with the field at ``path`` set to ``value``."""
    fields = {f.name: f for f in dataclasses.fields(config)}
    head = path[0]
    if head not in fields:
        known = ", ".join(sorted(fields))
        raise ValueError(f"no PPF-Tracker setting {name!r}; {type(config).__name__} has {known}")
    current = getattr(config, head)
    if dataclasses.is_dataclass(current):
        if len(path) == 1:
            raise ValueError(f"{name!r} is a group of settings: set one of its fields ({name}.X)")
        return dataclasses.replace(config, **{head: _set_field(current, path[1:], value, name)})
    if len(path) > 1:
        raise ValueError(f"{'.'.join(path[:1])!r} of {name!r} is a setting, not a group")
    kind = typing.get_type_hints(type(config))[head]  # the annotation, resolved
    union = typing.get_origin(kind) in (typing.Union, types.UnionType)
    kinds = typing.get_args(kind) if union else (kind,)
    if value is None:
        if type(None) not in kinds:
            raise ValueError(f"{name} cannot be None")
        return dataclasses.replace(config, **{head: None})
    (kind,) = [k for k in kinds if k is not type(None)]
    if typing.get_origin(kind) is Literal:
        if value not in typing.get_args(kind):
            raise ValueError(f"{name} takes one of {typing.get_args(kind)}, not {value!r}")
    elif kind is bool:
        if not isinstance(value, bool):
            raise ValueError(f"{name} takes true or false, not {value!r}")
    elif kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f"{name} takes a whole number, not {value!r}")
    elif kind is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"{name} takes a number, not {value!r}")
        if not math.isfinite(value):  # NaN and infinity: no setting means them (nor JSON)
            raise ValueError(f"{name} takes a finite number, not {value!r}")
        value = float(value)
    elif typing.get_origin(kind) is tuple:
        if not isinstance(value, (list, tuple)):
            raise ValueError(f"{name} takes a list, not {value!r}")
        value = tuple(value)
    elif not isinstance(value, kind):
        raise ValueError(f"{name} takes a {kind.__name__}, not {value!r}")
    return dataclasses.replace(config, **{head: value})


DATASET_SETTINGS: dict[str, dict[str, dict]] = {
    # Chosen on validation videos (held-out train instances; for the robot, videos of another
    # store seed), mean rotation error over the categories (or the robot's links), stride 1:
    # - ReArt-Videos (20 videos): a tight kinematic sigma (4 mm) and no root-motion prior,
    #   6.4 degrees against 7.3 with the defaults (stride 4: 8.2 against 8.0); dropping the
    #   support plane made it 9.0. Measured again with everything else as it is now
    #   (2026-12-23; the 60 videos of the Cauchy scale's choice below), the root-motion prior
    #   (RefineConfig's 30 deg/s, 0.3 m/s) is back on: mean over categories 4.37 -> 3.99
    #   degrees at stride 1 (44 of the 60 videos better, scissors 6.02 -> 4.88, every category
    #   lower; 2 videos lost either way) and 5.01 -> 4.98 at stride 4 (39 better; a part lost
    #   in 6 videos instead of 4: two scissors videos newly lost). 15 deg/s gave 6.97 and
    #   5.12, 60 deg/s 4.08 and 5.99. Without it the refined pose is the frame's vote (on a
    #   scissors validation video within a degree of it in every frame, the votes 0.5-26
    #   degrees off from one frame to the next); with it the root part's vote is weighed
    #   against where the part was. A tighter ICP start gate (10 and 5 degrees instead of 20)
    #   gave 4.25 and 4.31 at stride 1 with more scissors videos lost (3 and 4 of 12, against
    #   1), so the gate stays.
    #   Predicting the child parts (``velocity`` 0.5) tied there (6.23 -> 6.58 degrees at
    #   stride 1, 8.16 -> 7.86 at stride 4), so ReArt-Videos keeps the last estimate.
    #   Re-anchoring the part frames to the centre votes after 10 frames (``reanchor_frames``)
    #   took the mean translation over categories from 2.55 to 1.75 cm (5 frames: 1.81, 20:
    #   1.71) with rotation 6.23 -> 6.24 degrees (6.30, 6.43) and no video lost more. On
    #   PM-Videos' 52 validation videos (10 frames) translation fell for laptops, eyeglasses
    #   and scissors but rose for drawers, and eyeglasses and scissors each lost a part in 2
    #   of 12 videos instead of 1; on the robot's 10 the mean over links rose from 14.5 to
    #   16.0 degrees; both keep it off.
    # - The vote term's Cauchy scale 2 instead of 1 (``RefineConfig.vote_cauchy``) on
    #   ReArt-Videos and RobotArm-Videos: the vote's weight halves at 6 degrees from the refined
    #   pose instead of 3, so a pose that drifted while its model was fused there is pulled
    #   back by votes that disagree with it. ReArt-Videos (60 validation videos, stores of
    #   seeds 0-2), mean over categories 5.13 -> 4.43 degrees at stride 1 (2 videos lost either
    #   way), 6.18 -> 5.19 at stride 4 (lost 7 -> 6); 3 gave 4.62 (lost 5) and 5.24. The robot
    #   (the 10 videos of a seed-1 store's test split): mean over links 14.52 -> 12.33 at
    #   stride 1, 27.64 -> 22.16 at stride 4 (base 1.27 -> 1.31 and 1.89 -> 2.18). PM-Videos
    #   (60 videos) keeps 1: the eyeglasses rose from 7.04 to 9.62, the mean over categories
    #   3.69 -> 3.89 (docs/PPF_TRACKER.md has the table).
    # - ReArt-Videos keeps the fixed correspondence limit (``correspondence_m_per_s`` None): at
    #   stride 4 the widened one tied there (4.98 -> 5.06 degrees, 1.71 -> 1.79 cm, lost 6 ->
    #   5 of 60), where PM-Videos and the robot gained (docs/PPF_TRACKER.md).
    # - ReArt-Videos keeps the dynamic rule for its drawers and cutter blades too
    #   (``sliding_keyframes`` None): every frame a keyframe of theirs took its 24 drawer and
    #   cutter validation videos (stores of seeds 0-2, stride 1) from 3.94 to 4.10 degrees and
    #   1.79 to 2.07 cm, every part worse, none lost either way, where PM-Videos' drawers
    #   gained (docs/PPF_TRACKER.md).
    # - Every dataset (``RefineConfig``'s default, so not listed below): each part's geometric
    #   scale at least its observed points' median spacing (``RefineConfig.geo_sigma_spacing``
    #   1.0; 2026-12-25, first for PM-Videos). On the 60 PM validation videos (stores of seeds
    #   0-2, train ids 0048,0049; paired over videos, 95% intervals) the mean over categories
    #   went from 3.43 to 3.22 degrees at stride 1 (-0.21, -0.37 to -0.06; a part lost in 4 ->
    #   2 videos) and 3.68 -> 3.27 at stride 4 (-0.41, -0.53 to -0.29; 8 -> 3 lost), drawers
    #   and dishwashers gaining most, eyeglasses and scissors (0.7-0.9 mm spacing, under the
    #   4 mm floor) unchanged; on the 40 wide drawer validation videos 3.17 -> 3.01 (stride 1,
    #   translation 3.19 -> 2.90 cm) and 4.08 -> 3.09 (stride 4). 0.5 gave 3.19 and a uniform
    #   6 mm 3.41 at stride 1 (eyeglasses 6.30 -> 7.27). Then on ReArt-Videos' 60 validation
    #   videos: 4.04 -> 4.00 degrees at stride 1 (-0.04, -0.10 to +0.01) and 4.92 -> 4.77 at
    #   stride 4 (-0.16, -0.33 to -0.02; box -0.42), a part lost in 2 and 5 videos either way;
    #   on the robot's 20: 7.32 -> 7.41 at stride 1 (+0.09, -0.57 to +0.73; a link lost in 9
    #   -> 6 videos) and 10.62 -> 9.92 at stride 4 (-0.70, -3.40 to +1.85; 14 -> 13), links
    #   1-5 gaining, ``panda_link6`` (and at stride 1 the hand) losing. docs/PPF_TRACKER.md.
    # - ReArt-Videos: a point may be no part's (``segment_outliers``; 2026-12-25). Its crops
    #   are the mask grown by 6 pixels, so 18-40% of a small object's points are support or
    #   clutter, each of which went to some part. On the 60 validation videos 4.00 -> 3.76
    #   degrees at stride 1 (-0.24, -0.46 to -0.05; a part lost in 2 -> 1 videos) and 4.77 ->
    #   4.28 at stride 4 (-0.49, -0.93 to -0.14; 5 -> 2; the box 6.31 -> 3.85, lost 3 -> 0).
    #   PM-Videos' crops hold no clutter: unchanged but for its drawers at stride 4, lost in 0
    #   -> 2 of 12 (a fast drawer's points past its model, which the mask head is unsure of,
    #   went to no part). The robot (a 4-pixel margin, 10-20% clutter after the floor is
    #   dropped) tied: 7.41 -> 7.75 at stride 1 (+0.34, -1.10 to +2.25; lost 6 -> 5) and 9.92 ->
    #   10.33 at stride 4 (+0.42, -1.35 to +2.45; 13 either way). Both keep it off.
    # - ReArt-Videos keeps the drawers' fronts where the refinement put them (``front_quantile``
    #   None): on its 24 drawer and cutter validation videos placing them made stride 1 3.58 ->
    #   3.72 degrees, 1.84 -> 2.03 cm and stride 4 3.99 -> 4.09, 1.93 -> 2.03 cm (none lost
    #   either way), where PM-Videos' drawers gained (docs/PPF_TRACKER.md). Traced: in a third
    #   of its moves over 1 cm most of the deciding points were not the drawer's (background,
    #   the cabinet, the next drawer), and those moves were mostly wrong.
    "reart_videos": {
        "tracker": {
            "front_quantile": None,
            "segment_outliers": True,
            "velocity": 0.0,
            "reanchor_frames": 10,
            "correspondence_m_per_s": None,
            "sliding_keyframes": None,
        },
        "refine": {"kin_sigma_m": 0.004, "vote_cauchy": 2.0},
    },
    # - RobotArm-Videos (8 videos): its camera stands on a tripod, so the robot's base hardly
    #   moves in the image; 3 deg/s and 3 cm/s with the support plane dropped took the base
    #   from 22.6 to 2.2 degrees and the mean over the links from 25.0 to 16.3. Predicting
    #   the child links (``velocity`` 0.5, the default) took 10 videos of a seed-1 store from
    #   18.8 to 14.2 degrees over links (the 5173-step checkpoint). Levelling the base on
    #   the support plane every frame (``level_root``; those 10 videos, sampling seeds 0-3)
    #   took the base from 2.31 to 1.27 degrees at stride 1 and from 2.82 to 1.85 at stride
    #   4 (``static``: 2.18), the mean over links from 15.66 to 16.20 and from 32.54 to
    #   31.47; at frame 0 only: base 1.35 and 2.15, links 15.68 and 33.34
    #   (docs/PPF_TRACKER.md). On ReArt-Videos the plane is often a part's own face (box: 7.82 ->
    #   9.05 degrees at frame 0 only), so it is off there; PM-Videos' crops hold no support.
    #   The keyframe energy to the model's surface (``KeyframeConfig.distance``, the default
    #   elsewhere) made the links take a keyframe at 75 of 99 frames on average (seeds 1
    #   and 2; their first models hold 1-178 points) and took the mean over links from
    #   16.75 to 23.12 degrees (those 10 videos, sampling seeds 0-2; worse in 20 of the 30
    #   runs), so the robot keeps the distance to the nearest model point.
    #   Keyframes at least a third of a second apart (``KeyframeConfig.min_interval_s``, the
    #   default elsewhere) took the mean over links from 16.75 to 17.37 degrees (the same 30
    #   runs; per seed -0.20, +1.44, +0.62), so the robot keeps the paper's rule there.
    #   A tight kinematic sigma (4 mm, as ReArt-Videos'; 2026-12-24) took the mean over links
    #   of the 20 validation videos (test splits of paper stores of seeds 1 and 2) from 12.97
    #   to 9.94 degrees at stride 1 (a tie at stride 4): the votes are the robot's weak link,
    #   and a tighter chain carries the base's good pose down the arm. With it, predicting the
    #   child links by 0.7 of their last motion instead of 0.5 took stride 4 from 22.47 to
    #   15.73 degrees for a small loss at stride 1 (9.94 -> 10.01); both checked with a second
    #   sampling seed, and the settings tried beside them, in docs/PPF_TRACKER.md.
    #   The correspondence limit widened with the frame interval (``correspondence_m_per_s``,
    #   the default) took stride 4 from 15.73 to 14.02 degrees (lost 18 -> 16 of 20).
    #   With it, predicting by 0.85 instead of 0.7 took stride 1 from 10.01 to 8.54 degrees
    #   and stride 4 from 14.02 to 13.12 (sampling seed 1: 11.10 -> 9.71 and 15.52 -> 12.71),
    #   while a link was lost in more videos (stride 1: 13 -> 17 and 17 -> 18 of 20; stride
    #   4: 16 -> 16 and 17 -> 19): lower errors on the whole, more excursions past 30 degrees.
    #   A prior on each revolute joint's turn since the prediction (``joint_motion_deg_per_s``
    #   30, 2026-12-24), meant for the nearly symmetric hand, which the prediction and its own
    #   geometry let turn end over end: the 20 validation videos went from 9.07 to 7.22
    #   degrees at stride 1 (a link lost in 9 instead of 16), sampling seed 1 10.46 -> 8.63
    #   (15 -> 9), stride 4 12.31 -> 10.71 (14 either way); 15, 60 and 120 degrees/s and the
    #   previous estimate as its reference in docs/PPF_TRACKER.md.
    "robotarm_videos": {
        "tracker": {"remove_support": True, "level_root": "every", "velocity": 0.85},
        "refine": {
            "kin_sigma_m": 0.004,
            "root_motion_deg_per_s": 3.0,
            "root_motion_m_per_s": 0.03,
            "vote_cauchy": 2.0,
            "joint_motion_deg_per_s": 30.0,
        },
        "keyframes": {"distance": "points", "min_interval_s": 0.0},
    },
}
"""Settings per dataset that differ from :class:`TrackerConfig`'s defaults (PM-Videos')."""
