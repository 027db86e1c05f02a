"""The tracker's options: what it solves, how robustly, and what it does when a limb is lost.

:class:`TrackerOptions` is a frozen dataclass, shared by the Python API, ``pintrack track --set`` and the
benchmark; its attributes' docs give the measurements each default was chosen on (BENCHMARKS.md has the
tables). :data:`PRESETS` names the option sets ``pintrack track --method`` offers. ``Tracker`` and
``FrameResult`` in the docs below are :mod:`pintrack.tracker`'s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pintrack.errors import InitError, NameNotFoundError

RESTARTS = ("flow", "plain-flow", "velocity")  # the starting poses TrackerOptions.restarts may name
RECALL_TRIGGERS = ("background", "model")  # what TrackerOptions.recall_trigger may name

# the parts the sweep looks for by default (TrackerOptions.sweep_parts): a body naming none is not swept
DEFAULT_SWEEP_PARTS = ("hand",)


@dataclass(frozen=True)
class TrackerOptions:
    """How the tracker solves each frame.

    Attributes:
        levels: pyramid levels (1 = full resolution only; 0 = from the frame size, as many as keep the
            coarsest level at least ``coarsest_width`` pixels wide: 2 at 320x240, 3 at 640x480, so that a
            motion of so many percent of the picture per frame is caught whatever the resolution).
        iterations: Gauss-Newton iterations at each level.
        fine_iterations: Gauss-Newton iterations at full resolution (0: ``iterations``). Each accepted step
            there moves the parts about 0.6 times as far as the one before (measured on Tai Chi: the solve
            converges linearly, in part because the brightness gain and offset are refitted between pose
            steps; solving them jointly converged faster and tracked worse, BENCHMARKS.md), so four steps
            leave a part short of where its pixels put it, and the shortfall carries into the next frame.
            Eight against four, on 96 seeded 90-frame renderings (seeds 0-15 of Tai Chi, the three CMU
            clips, the Xsens and the stocky bodies; BENCHMARKS.md): the geometric mean of the median errors
            3.31 -> 2.63 px, lower on 77 of the 96 and on every sequence family in median, mean and worst
            frame, at about seven tenths of the speed (see :meth:`fast`). A single rendering can still go
            either way.
        coarsest_width: the narrowest coarsest level the automatic ``levels`` allows [px].
        robust: Cauchy weights on the residuals (shadows, occlusion, background leaking in).
        reparam: spherical joints near their singularity re-parametrised at every step (no gimbal lock).
        reparam_from_deg: a spherical joint is re-parametrised while its middle angle is beyond this, i.e.
            within 30 degrees of the singularity at 90 (|cos| < 1/2); nearer zero it steps in its URDF
            angles, whose limits are exact (0: always re-parametrised; see :func:`pintrack.reparam.reparametrised`).
        keyframe_weight: weight of the first-frame appearance model's rows in the cost against the previous
            frame's (0 = off). It scales the cost only: the confidence and the photometric fit count the
            model's pixels in full whatever the weight.
        photometric: fit a brightness gain and offset per part and template (shading changes).
        lighting: with ``photometric``, also fit one distant light shared by every part and relight each
            template pixel for the way its normal has turned (:mod:`pintrack.lighting`): a part's gain and
            offset cannot follow one side of it brightening as the other darkens, and the solve took that
            change up by rolling the part about its long axis. The light is fitted once a frame, at its
            solution, so each solve relights with the last frame's. On 96 seeded 90-frame renderings the
            geometric mean of the median errors went 2.43 -> 1.89 px (lower on 75 of 96), the mean error
            3.84 -> 3.33 and the mean worst frame 11.92 -> 10.44; on 96 more that played no part in it,
            2.53 / 3.95 / 11.90 -> 2.02 / 3.48 / 10.68 (lower on 73); over 300 frames (24 renderings)
            10.67 / 18.49 / 50.09 -> 8.94 / 14.43 / 40.01 (lower on 15, higher on 9). Tai Chi's worst
            frames rose on the first set (mean 2.18 -> 3.12 px), not on the second (2.41 -> 2.34).
            Fitting the light at every evaluation of the solve did a little better on the first set (1.83 /
            3.06 / 9.86) and no better on the second (2.04 / 3.52 / 11.17), at half the speed
            (BENCHMARKS.md).
        light_ridge: weight of the prior holding the light at the last frame's, per unit of pixel weight
            [grey^2 per unit of light squared]; the light is seen only as far as the normals turn. With the
            light fitted at every evaluation, on the first 96 renderings, 1000 gave 2.07 / 3.50 / 10.70 (a
            light slower to follow) and 10 gave 1.76 / 3.28 / 10.66 (lower medians, higher means and worst
            frames) against 1.83 / 3.06 / 9.86 at 100.
        gain_range: (low, high) the fitted gain is kept within (low <= 1 <= high). A part that has slid off
            its texture correlates poorly with its template, and a free gain fades the template's contrast
            to match: the part's cost then falls without the part coming back. With (0.5, 2), the range
            before, the geometric mean of the median errors on 96 seeded 90-frame renderings was 2.63 px;
            with (0.7, 1 / 0.7) it is 2.42, lower on 60 of them (chosen on seeds 0-3, 2.74 -> 2.22; seeds
            4-15, which played no part in it, 2.60 -> 2.50; BENCHMARKS.md).
        template_gradient: use the template's gradient at its own pixel (the paper's single linear system)
            instead of the warped current frame's.
        relight_jacobian: the normal equations take in how the relit template's brightness changes as a
            part turns under the light (:func:`pintrack.lighting.relit_turn_rate`), not only the image's
            gradient: the linearisation of the cost the solve judges its steps by. Without it a limb rolling
            under a known light is stepped as if its shading stayed put, and its roll jumps (a forearm's
            pronation 26 degrees in one frame of Tai Chi, given the renderer's light). Left out when
            ``first_light`` finds the first frame unshaded.
        first_light: the light starts at the one that best explains the first frame's shading across the
            parts (:func:`pintrack.lighting.light_from_shading`) instead of at none, from which the frame-to-
            frame fit learnt it too slowly (a fifth of the renderer's strength after 20 frames), while the
            shading it did not relight held a rolling limb back. A light weaker than ``min_first_light`` says
            the frame is unshaded: the light then starts at none and ``relight_jacobian`` is left out, the
            tracker as with both off. Why: on unshaded renderings the fit finds at most 0.30 (texture read
            as shading; one rendering of 20 under JPEG 15 gave 1.06), and with that light both did worse
            over 300 frames (16 renderings, seeds 40-43: the geometric mean of the medians 2.56 -> 3.35 px,
            lower on 6, higher on 10); on shaded ones it finds
            0.80-1.23 (the renderer's is 1.67), and over 300 frames both did better (4.41 -> 3.15 px, lower
            on 14 of 16, p 0.004; the mean worst frame 23.78 -> 15.70). Over 90 frames on the shaded held-out
            seeds 40-52 (52 renderings) the medians went 1.55 -> 1.37 px (lower on 31, higher on 21), the
            mean worst frame 8.79 -> 8.25, 131_01 within 10 px on 5 renderings of 13 (2 without), the
            shoulders' rotation 9.7 / 5.2 -> 5.2 / 3.6 degrees and the elbows' pronation 17.1 / 14.8 ->
            12.7 / 12.1; 131_02 did worse (mean worst frame 7.47 -> 8.92). Each of the two alone did worse.
            ``make demo``'s rendering is one they do worse on (1.20 / 4.12 -> 2.08 / 12.16 px over its 120
            frames), though over Tai Chi seeds 0-11 the worst frame was lower on 10 of 12. Off in the flow
            preset, which did worse with both on the real clips (BENCHMARKS.md, "The first frame's light,
            taken where the frame is shaded").
        min_first_light: the least strength of the first frame's light (``first_light``) for the frame to
            count as shaded, in units of the ambient light (:func:`pintrack.lighting.shading`).
        max_points: at most this many template pixels per level and template (a fixed-seed subset).
        damping: Levenberg-Marquardt damping, relative to the diagonal of the normal matrix.
        min_facing: template pixels whose surface normal faces the camera less than this are left out.
        tolerance_px: a level stops iterating when no part moves more than this [level px].
        margin: template pixels within this many pixels of a silhouette or occlusion boundary are left
            out at full resolution (halved per coarser level, at least 1).
        prior_pixels: weight of the step prior: each part's centre and ends resist moving as much as this
            many template pixels of gradient 10 grey/px would (steadies parts the image barely sees).
        twist_torso: the torso rotates about the camera origin (Bregler and Malik's twist) instead of about
            its own origin; a baseline for the paper's claim that this couples rotation and translation.
        min_part_pixels: a part with fewer template pixels than this at the full margin uses a margin of one.
        min_evidence: a joint parameter whose parts have less than this many (weighted) template pixels at
            full resolution (a quarter of it per coarser level) is held for the step.
        flow_init: start each frame from the pose predicted by dense optical flow (OpenCV's DIS) fitted
            at the body's pixels, instead of from the last pose: a wider reach for fast, weakly textured
            limbs (real video), at some cost in time.
        restarts: other starting poses a frame is solved from again when its confidence (see
            :class:`FrameResult`) falls more than ``restart_drop`` below the last frame's: ``"velocity"`` (the
            last frame's motion repeated) and ``"flow"`` (dense optical flow's prediction, as ``flow_init``);
            the solution with the lowest robust cost at full resolution wins (but see ``restart_chains``). A
            fast limb that leaves the pyramid's reach from the last pose (a kick) is caught from the one
            ahead of it. On 20 seeded 90-frame renderings ``("velocity",)`` cut the geometric mean of the
            median errors from 4.58 to 3.79 px; adding ``"flow"`` gave 3.85, no better, for a dense flow per
            restart (BENCHMARKS.md). Under ``flow_init`` the ``"flow"`` start is the frame's own start, so it
            is not solved again. ``"plain-flow"`` is the same dense flow fitted by plain least squares, without
            the robust weights that drop a fast hand as an outlier of the torso's motion (the two-stage
            baseline's fit; the flow is computed once a frame for both). With ``flow`` options on the real
            clips (book / sister / walk, three starts each) the mean error went 0.302-0.304 / 0.206-0.237 /
            0.127-0.130 -> 0.287-0.296 / 0.207-0.234 / 0.112-0.119 shoulder widths, at about 15 % less speed;
            not in the preset, as the gain is smaller than these clips' swing between settings.
        restart_drop: the fall in confidence from the last frame that sets off the restarts. At 0, any fall
            does: more accurate and much slower. On 96 seeded 90-frame renderings the geometric mean of the
            median errors went 2.42 -> 2.32 px against 0.01 (lower on 56, higher on 34), and on 96 more that
            played no part in the choice 2.53 -> 2.42 (lower on 57, higher on 29); Tai Chi ran at 26 instead
            of 46 frames per second at 320x240 (BENCHMARKS.md).
        restart_chains: a restart also assembles a pose from the solutions' chains (limbs, spine), each
            from the solution whose pixels on that chain cost least, and keeps it if it costs less once
            solved again at full resolution (on the same 20 renderings, 3.88 -> 3.44 px; on 20 more, 5.05 ->
            4.46 px; over 300 frames, mixed: see BENCHMARKS.md).
        recall: each chain (limb) remembers its joint angles from the last frame where it was tracked well;
            on a frame where it has slipped, the frame is restarted once more from its solution with those
            angles put back (the restart's chains then keep, limb by limb, whichever fits its pixels better). A
            limb usually slips off its pixels over a few frames, so the angles from before are nearer the
            truth than the velocity extrapolated from after. What "well" and "slipped" mean is
            ``recall_trigger``'s. With the background trigger, on 96 seeded 90-frame renderings the geometric
            mean of the median errors / mean error / mean worst frame went 1.89 / 3.33 / 10.44 -> 1.67 / 2.94
            / 9.60 px (lower on 49 of 96, higher on 24; 51 renderings meeting the core issue's bars against
            42); on 96 more that played no part in it, 2.02 / 3.48 / 10.68 -> 1.80 / 2.96 / 9.20 (lower on 55,
            higher on 24; 48 against 45); over 300 frames (24 renderings) 8.94 / 14.43 / 40.01 -> 6.84 / 9.84
            / 28.93 (lower on 15, higher on 9; 131_03 31.5 -> 14.4 px). With the model trigger, the rule
            before, it was off: on an older tracker it gained over 90 frames (2.42 -> 2.35 px) and lost over
            300 (mean error 18.5 -> 20.7, mean worst frame 50.1 -> 56.4). On the real clips the default
            preset's elbow and wrist error on book / sister / walk goes 0.405 / 0.280 / 0.280 -> 0.388 / 0.299
            / 0.442 shoulder widths with it, so :meth:`flow`, the preset for real video, keeps it off
            (BENCHMARKS.md).
        recall_confidence: (lost below, kept from) for ``recall``, each in [-1, 1].
        recall_trigger: what marks a chain lost for ``recall``: ``"model"``, one of its parts agreeing with the
            first-frame model below ``recall_confidence[0]``; or ``"background"``, more than half of one of its
            parts' last-frame pixels having moved as the background did rather than as the body did (see
            :meth:`Tracker._background_share`), its angles then remembered only where every part's share is
            under a fifth as well. A limb lost on the background can still correlate 0.6-0.8 with the
            first-frame model, but its pixels move with the background.
        search: with ``recall``, a chain marked lost is also searched for (:mod:`pintrack.search`): its angles
            sampled widely, part by part, and scored by how well its parts' first-frame appearance fits the
            frame at full resolution; the frame is restarted from the winner as well as from the recalled
            angles, and that restart judges the lost chains by their first-frame model alone (their last-frame
            pixels are those of the place they slipped to, and hold them there). The recall brings a limb
            back to where it was; the search finds it where it has gone, a swing no pyramid level reaches. On
            96 seeded 90-frame renderings the geometric mean of the median errors / mean error / mean worst
            frame went 1.67 / 2.94 / 9.60 -> 1.60 / 2.71 / 9.62 px (53 renderings meeting the core issue's
            bars against 51); on 96 more that played no part in it, 1.80 / 2.96 / 9.20 -> 1.57 / 2.75 / 9.73
            (57 against 48); over 300 frames (24 renderings) 6.84 / 9.84 / 28.93 -> 4.00 / 6.76 / 25.94
            (lower on 21). It costs a seventh of the speed there (19 against 22 frames per second, the median
            over renderings). The worst frames of 90 stay: the limbs lost longest on the CMU clips are hidden
            behind the torso, where the first-frame model has nothing to be matched with. On the real clips
            it does harm (the default preset's book / sister / walk 0.388 / 0.299 / 0.442 -> 0.653 / 0.317 /
            0.845 shoulder widths: plain clothes give the model little to find a limb by), and :meth:`flow`
            keeps the recall, and so the search, off (BENCHMARKS.md).
        search_every: a lost chain is searched at most once in this many frames (it is usually marked lost
            again on the frames after it was found: its pixels there came from the background of the frame
            before), and the sweep (``sweep_every``) searches none sooner than this after its last search.
        search_min_seen: a lost chain is searched for only if at least this share of its first-frame model
            faces the camera inside the frame at its solution (:func:`pintrack.search.seen_share`). A limb
            seen from the side the first frame did not see scores near 0 at its true angles, and the search
            can only find a pose that turns the modelled side back into view: on the core issue's 131_01
            rendering, seen from the side in its last ten frames, that took the error from 9 to 26 px (with
            0.15, its worst frame is 10.12 px). With 0.15, on 96 seeded 90-frame renderings the geometric
            mean of the median errors / mean error / mean worst frame went 1.60 / 2.71 / 9.62 -> 1.61 / 2.73
            / 9.36 px (51 renderings meeting the core issue's bars against 53; the median changed on 3); on
            96 more, 1.57 / 2.75 / 9.73 -> 1.55 / 2.67 / 9.44 (57 against 57); over 300 frames (24
            renderings) 4.00 / 6.76 / 25.94 -> 4.06 / 5.87 / 20.62 (131_03's mean worst frame 76.8 -> 45.5).
            At 0.3 it gained more over 90 frames and lost over 300 (the median higher on 13 of 24): a chain
            whose solution has turned its model away has often slipped, and the search is what brings it
            back (BENCHMARKS.md).
        search_coverage: the weight, in the search, of the foreground a sample of a lost chain covers
            (:func:`pintrack.search.coverage_scores`) beside its appearance score (0: off). The foreground is
            the frame's departure from a mosaic of the background gathered from the frames before
            (:class:`pintrack.background.BackgroundMosaic`), kept while ``recall_trigger`` is "background" (it
            needs the background's motion). The first-frame model alone cannot tell a limb on its pixels from
            one on the background or the torso where the model is small or seen from one side; at 14 of the 15
            searches on the core issue's 131_01 rendering (without this option) the true angles covered less
            background and left less foreground bare than both the solution and the search's pick did. On 96
            seeded 90-frame renderings (seeds 0-15 of Tai Chi, the three CMU clips, the Xsens and the stocky
            bodies) the geometric mean of the median errors / mean error / mean worst frame went 1.61 / 2.79 /
            9.46 -> 1.51 / 2.47 / 8.31 px (56 renderings meeting the core issue's bars against 49; the median
            lower on 48, higher on 30); on the held-out seeds 16-28 of Tai Chi and the CMU clips (52), 1.93 /
            3.34 / 11.78 -> 1.79 / 3.01 / 10.17 (19 meeting against 21; lower on 28, higher on 16). Weights 0.5
            and 2 did no better than 1 on seeds 0-7, nor did the mean evidence under the silhouette instead of
            its sum (BENCHMARKS.md).
        sweep_every: with ``search``, every this many frames each chain of ``sweep_parts`` is searched for
            as a lost one is, though the background test has not marked it lost, one chain a frame in turn,
            and none on a frame where a chain is marked lost (0: off). The restart from the search's pick then
            judges it as it does any chain, by its pixels' photometric cost. The background test marks a limb
            lost only where its pixels are seen to move with the background; one that slips onto the torso,
            or over a background that barely moves, is seldom marked, and so seldom searched: on the core
            issue's 131_01 rendering the left arm is over 30 px off on 39 of the frames from 49 on, marked
            lost on 4 of them and searched on 2 without the sweep. At 5 (the default) on the arms, on the
            held-out seeds 40-52 of Tai Chi and the CMU clips (52 90-frame renderings) the geometric mean of
            the median errors / mean error / mean worst frame went 1.67 / 2.86 / 9.99 -> 1.55 / 2.50 / 8.79
            px (32 renderings meeting the core issue's bars against 25; the median lower on 33, higher on
            19), and over 300 frames (seeds 0-3 of six families, 24) 3.76 / 5.01 / 14.78 -> 2.96 / 4.51 /
            15.12 (the median lower on 13, higher on 11); with the searches' draws seeded otherwise, 1.69 /
            2.66 / 9.14 and 2.81 / 4.49 / 15.00. Every 10 frames, on the arms or on every limb, it gained
            nothing. On the core issue's bench the worst frame is within 10 px on three renderings of four
            (two with the sweep off), 131_01's 18.87 px (14.23 off), at 19-26 frames per second against
            20-33 off (BENCHMARKS.md, "The sweep by default" and "Sweeping the arms").
        sweep_parts: the chains ``sweep_every`` sweeps: those carrying a part whose name holds one of these
            (case-insensitive). ``("hand",)``, the default: the arms, on the default body and on the Xsens
            one; on a body that names no part so, nothing is swept. Other names that match no part are
            refused.
        restart_coverage: at the restart after a search or recall, a lost chain takes its angles from the
            solution whose chain covers the most foreground (:func:`pintrack.search.coverage_scores`, as in the
            search) if it leads every other solution by more than this, whatever their photometric costs;
            otherwise the photometric cost judges it (2: never, coverage scores lie in [-1, 1]). Needs the
            mosaic ``search_coverage`` keeps. A lost limb's first-frame model is what lost it: at the 21
            restarts on the core issue's 131_01 rendering where the solutions put the lost chain more than 5 px
            apart, the photometric cost chose one over 2 px worse than the best at 14, this rule at 5. On 96
            seeded 90-frame renderings (those of ``search_coverage``) the geometric mean of the median errors /
            mean error / mean worst frame went 1.51 / 2.47 / 8.31 -> 1.44 / 2.36 / 8.18 px (55 renderings
            meeting the core issue's bars against 56; the median lower on 32, higher on 23; BENCHMARKS.md).
        foreground_weight: weight of the silhouette term in the solve: each last-frame template pixel costs as
            much for lying over the background as a photometric residual of sqrt(weight) grey per pixel of its
            distance to the nearest foreground (Cauchy, scale ``_OUTSIDE_SCALE_PX`` at full resolution). The
            foreground is judged against the background mosaic (:class:`pintrack.background.BackgroundMosaic`,
            kept for this term as well as for ``search_coverage``; 0: off). Its rows join the photometric
            ones in the normal equations and its cost the photometric cost, so every step, restart and chain
            choice weighs it (see :meth:`Tracker._outside_rows`). The first-frame model's pixels do not take
            part (they lie where the last frame's do). A limb that slides off its pixels over a few frames
            (the core issue's worst frames) first leaves part of itself over the background, where its
            photometric residuals are outliers the Cauchy weights ignore; this term still pulls. On the
            held-out seeds 40-52 of Tai Chi and the CMU clips (52 90-frame renderings) the geometric mean of
            the median errors / mean error / mean worst frame went 1.79 / 2.89 / 10.85 -> 1.67 / 2.86 / 9.99
            px (25 renderings meeting the core issue's bars against 20; the median lower on 33, higher on
            19). Weight 10 gave 1.75 / 2.85 / 9.74 there (the median higher on 30 than at 20), and weight 50
            did worse than 20 on 13 renderings of seeds 0-7. It costs about a sixth of the speed in memory,
            and less within the bench's noise (BENCHMARKS.md, "The silhouette term").
        colour_weight: weight, in the search's score, of each telling part's colour: how much of the part's
            silhouette covers pixels whose chroma is more like its first-frame colours than like those of
            what the rest of the body (or the background) puts there (:mod:`pintrack.colour`; in [-1, 1]
            a part, beside the appearance score's [-1, 1]). Only parts whose colours the rest of the body
            does not share take part: bare hands, not sleeves the sweater's colour. A grey video has no
            colour, and this does nothing there (0: off); the synthetic renderings' parts are tinted only
            slightly, and few of them tell. 1 in ``flow()``, where it lets the sweep run: on the real clips
            the sweep alone took walk from 0.134 to 0.185 shoulder widths, moving its right wrist off its
            hand (BENCHMARKS.md, "Colour in the search"). In the default preset it did harm there (walk
            0.288 -> 0.322).
        sweep_needs_colour: the sweep (``sweep_every``) searches only the chains with a part whose colour
            tells it from the rest of the body (a bare hand, :attr:`pintrack.colour.ColourModel.telling`),
            which ``colour_weight`` then scores (``flow()``). Without the colour the sweep did harm under
            ``flow()``: on the real clip walk (above), and on the 52 held-out synthetic renderings, whose
            parts are only slightly tinted (mean worst frame 13.81 -> 15.76 px, renderings meeting the
            core issue's bars 19 -> 12; BENCHMARKS.md, "Colour in the search").
        colour_skin: a hand (a part ``sweep_parts`` names) whose first-frame colours do not tell it from the
            rest of the body is given a generic skin colour instead (:meth:`pintrack.colour.ColourModel.with_skin`;
            the part named ``head`` left out of what it must differ from): for bare hands the first frame
            hides. This assumes bare hands. On ``flow()``; see ``colour_judge``.
        colour_judge: in the restart after a sweep, a swept chain takes the angles of the solution whose
            telling parts' colour score (the search's) leads the photometric choice's by more than this,
            the best such score of the solutions whose elbow (the joint after the chain's first part) lies
            within ``_JUDGE_ELBOW`` (3 %) of the frame's width of the photometric choice's (0: off; 0.5 in
            ``flow()``). The sweep's picks on sister's lost left arm had elbow and wrist right while costing
            1.3-2.6 times the tracked arm photometrically, so the photometric judge kept the tracked arm; on
            book the wrong picks, the wrist right by an elbow moved off its own, led by colour as much, and
            the elbow test is what tells them. With ``colour_skin`` on the real clips the mean error went
            0.278 / 0.238 / 0.122 -> 0.278 / 0.110 / 0.134 shoulder widths, and 60.2 / 80.2 / 99.1 -> 60.2 /
            93.6 / 98.6 % within 0.3; sister's figures held for leads 0.3-0.7 and elbow tolerances 0.01-0.02
            (BENCHMARKS.md, "Colour in the search"). With ``sweep_from_elbow`` the tolerance is 3 % (the solve
            from a pick from the elbow moves the elbow a little), and the clips held for leads 0.3-0.7.
        sweep_from_elbow: the sweep (``sweep_every``) also searches each swept chain with a part of telling
            colour from its elbow: the joints that move the elbow held (the shoulder's flexion and
            abduction), the upper arm's roll searched with the forearm and the hand
            (:func:`pintrack.search.elbow_held`), the colour in the score. Its pick is one more start of the
            restart, where ``colour_judge`` can take it: it keeps the elbow, as the whole arm's search's
            picks did not on book, where the hands rise to the chin over an untextured sleeve and the elbows
            stay by the sides. It costs about a seventh of the speed on the real clips. Off by default; on
            in ``flow()``.
        keyframe_like_template: the first-frame model's pixels count only where a fresh template would take
            them at the last pose, facing the camera and inside their part's silhouette, at the lesser of
            their facing then and now (:meth:`Tracker._visible`); off (the default): wherever the z-buffer
            shows them, at their first-frame weight. Better over 90 frames, worse over 300, so not the
            default. On seeds 0-15 of six families (96 90-frame renderings) the geometric mean of the median
            errors / mean error / mean worst frame went 1.42 / 2.28 / 7.50 -> 1.24 / 2.07 / 6.45 px (the
            median lower on 65), on the held-out seeds 40-52 (52) 1.67 / 2.86 / 9.99 -> 1.56 / 2.78 / 9.69
            (lower on 25, higher on 27), and about a fifth faster. Over 300 frames (seeds 0-3 of the six, 24)
            3.76 / 5.01 / 14.78 -> 5.26 / 7.41 / 19.40, the median higher on 18: the model, which holds the
            parts against drift, counts fewer pixels as they turn. On the bench's renderings it was worse on
            three of four, and on the real clips with ``flow()`` 0.306 / 0.238 / 0.135 -> 0.275 / 0.283 /
            0.164 shoulder widths (BENCHMARKS.md, "The first-frame model seen as a fresh template").
        visibility_ahead: both templates' pixels count only where the z-buffer shows them at the pose this
            frame is predicted at (the last frame's velocity kept), as well as at the last frame's pose
            (:meth:`Tracker._seen_ahead`). A forearm that swings across the torso covers torso pixels that
            the test at the last pose still counts, and those pull the solution off the truth. On frames
            50-89 of the core issue's 131_01 rendering (seeds 40 and 41; fast arm swings), with both
            templates at the true pose of the frame before and the solve started at the truth, the solution
            moved off it by 0.82 / 0.84 px on average, at most 5.8 / 9.0 px; with the option 0.53 / 0.54,
            at most 1.5 / 2.4. On the seed sets it is level, not the default: held out (seeds 40-52 of Tai
            Chi and the CMU clips, 52) 1.56 / 2.24 / 9.13 -> 1.49 / 2.21 / 8.43 px (geometric mean of the
            median errors / mean error / mean worst frame; the median lower on 35, higher on 17), on seeds
            60-72 (52) 1.67 / 2.36 / 9.81 -> 1.62 / 2.36 / 9.37 (lower on 23, higher on 29), over 300 frames
            (24) 2.74 / 3.44 / 13.99 -> 2.94 / 3.82 / 14.25 (lower on 13, higher on 11; the default with
            other draws, ``seed=7``: 2.89 / 3.80 / 14.21). 131_01's mean worst frame went 16.2 -> 12.8 and
            17.8 -> 13.4 px over 90 frames (BENCHMARKS.md, "A limb's reach").
        blas_threads: numpy's BLAS runs on at most this many threads while a frame is tracked, and as before
            after it (0: as the caller has it). The tracker's matrices are small (a few thousand rows by at
            most 34 columns), and handing them to threads costs more than it gives: on a 2-core AMD EPYC
            the core issue's bench went from 17.0 / 9.7 / 14.3 / 12.6 to 27.3 / 13.7 / 19.2 / 15.1 frames
            per second (Tai Chi / 131_01 / 131_02 / 131_03) with the same errors (BENCHMARKS.md).
        scene_thread: a frame's scene work (the background's motion, the background mosaic and the distance
            to the foreground) runs on a second thread while the templates are taken on the caller's; every
            result is the same to the bit either way. Most of that work is OpenCV's and numpy's on whole
            frames, which let go of the interpreter, so it overlaps (BENCHMARKS.md, "The scene on a second
            thread"). Off, for a process that already keeps every core busy, it runs before the solve as
            the rest does.
        seed: the seed of the tracker's random draws: the pixel subsets of the solve (``max_points``) and
            the search's samples, each search seeded by the frame and the chain too, so that how many came
            before it changes nothing of it. The tracking differs from seed to seed as the searches find a
            limb or miss it: on the held-out seeds 40-52 of Tai Chi and the CMU clips (52 90-frame
            renderings), the searches' draws alone seeded two ways gave 1.55 / 2.50 / 8.79 and 1.69 / 2.66 /
            9.14 px (geometric mean of the median errors / mean error / mean worst frame), a spread to weigh
            any change against (BENCHMARKS.md, "The sweep by default").
        lost_confidence: a frame whose confidence (see :class:`FrameResult`) is below this is flagged lost
            (0.7: on 240-frame runs of the four benchmark sequences, 93 % of the frames so flagged were over
            10 px off and 97 % over 6 px; a lost hand or forearm alone weighs too little to be flagged).
    """

    levels: int = 0
    iterations: int = 4
    fine_iterations: int = 8
    coarsest_width: int = 160
    robust: bool = True
    reparam: bool = True
    reparam_from_deg: float = 60.0
    keyframe_weight: float = 1.0
    photometric: bool = True
    lighting: bool = True
    light_ridge: float = 100.0
    gain_range: tuple[float, float] = (0.7, 1 / 0.7)
    template_gradient: bool = False
    relight_jacobian: bool = True
    first_light: bool = True
    min_first_light: float = 0.5
    max_points: int = 5000
    damping: float = 1e-3
    min_facing: float = 0.25
    tolerance_px: float = 0.01
    margin: int = 2
    prior_pixels: float = 1.0
    min_evidence: float = 4.0
    min_part_pixels: int = 30
    twist_torso: bool = False
    lost_confidence: float = 0.7
    flow_init: bool = False
    restarts: tuple[str, ...] = ("velocity",)
    restart_drop: float = 0.01
    restart_chains: bool = True
    recall: bool = True
    recall_confidence: tuple[float, float] = (0.5, 0.8)
    recall_trigger: str = "background"
    search: bool = True
    search_every: int = 5
    search_min_seen: float = 0.15
    search_coverage: float = 1.0
    sweep_every: int = 5
    sweep_parts: tuple[str, ...] = DEFAULT_SWEEP_PARTS
    restart_coverage: float = 0.1
    foreground_weight: float = 20.0
    colour_weight: float = 0.0
    sweep_needs_colour: bool = False
    colour_skin: bool = False
    colour_judge: float = 0.0
    sweep_from_elbow: bool = False
    keyframe_like_template: bool = False
    visibility_ahead: bool = False
    blas_threads: int = 1
    scene_thread: bool = True
    seed: int = 0

    def validate(self) -> None:
        """Check every option that can be checked without a body (the tracker checks ``sweep_parts``).

        Raises:
            InitError: a numeric option is out of its range, or ``gain_range`` or ``recall_confidence`` is
                malformed.
            NameNotFoundError: a restart or recall trigger is not one of :data:`RESTARTS` or
                :data:`RECALL_TRIGGERS`.
        """
        for name, (lo, hi) in _BOUNDS.items():
            value = getattr(self, name)
            if not lo <= value <= hi:
                raise InitError(f"tracker option {name}={value!r} must be within [{lo}, {hi}]")
        low, high = self.gain_range
        if not (np.isfinite(low) and np.isfinite(high) and 0 < low <= 1 <= high):
            raise InitError(f"gain_range {tuple(self.gain_range)} must hold 1: 0 < low <= 1 <= high")
        lost_below, kept_from = self.recall_confidence
        if not -1 <= lost_below <= kept_from <= 1:
            raise InitError(f"recall_confidence {tuple(self.recall_confidence)} must be (lost below, kept "
                            "from) with -1 <= lost below <= kept from <= 1")
        for name in self.restarts:
            if name not in RESTARTS:
                raise NameNotFoundError("restart", name, RESTARTS)
        if self.recall_trigger not in RECALL_TRIGGERS:
            raise NameNotFoundError("recall trigger", self.recall_trigger, RECALL_TRIGGERS)

    @classmethod
    def flow(cls) -> TrackerOptions:
        """For real video: each frame starts from the pose that dense optical flow (DIS) predicts.

        On the real clips of ../shared/data/video (fast hands, plain clothes) it took the elbow and wrist
        error from 0.460 / 0.250 / 0.345 to 0.306 / 0.238 / 0.135 shoulder widths (book / sister / walk, at
        aeb5ed6). On 96 seeded synthetic renderings it did worse than the default (geometric mean of the
        median errors 2.70 against 2.42 px: better on 131_02 and 131_03, worse on Tai Chi, 131_01 and the
        Xsens body). At aeb5ed6 it runs at about the default's speed (BENCHMARKS.md).
        Every spherical joint is re-parametrised at every step here: on those clips (with the model below
        at weight 1) that gave 0.315 / 0.245 / 0.204 shoulder widths against 0.277 / 0.351 / 0.261 with
        the default 60-degree rule.

        The first-frame appearance model weighs 0.15 of the last frame here, not 1: a real person's clothes
        fold and their hands turn, so the first frame is a poorer likeness than on a rendering, and pulling
        towards it cost more than the drift it prevents. On those clips (book / sister / walk) the mean
        error went 0.320 / 0.304 / 0.215 -> 0.228 / 0.207 / 0.161 shoulder widths; every weight from 0.1 to
        0.5 did better than 1 on the mean of the three (BENCHMARKS.md). The model still scores the frames
        (confidence, restarts).

        It keeps four iterations at full resolution: with eight the clips went 0.257 / 0.201 / 0.163.
        It keeps the wider gain range of before, (0.5, 2): with the default's the clips went 0.274 / 0.206 /
        0.146 -> 0.298 / 0.241 / 0.142. Those figures are from before the light was fitted (``lighting``);
        with it the clips go 0.281 / 0.153 / 0.143, and 59.0 / 84.6 / 97.4 % of the points are within 0.3
        shoulder widths against 59.3 / 81.7 / 94.0.
        Leave ``recall`` off here: on those clips a part's agreement with the first frame falls whenever
        the clothes fold or a hand turns, so the recall fired on most frames and pulled the limbs back to
        stale angles (0.274 / 0.206 / 0.146 -> 0.286 / 0.412 / 0.369, at two thirds of the speed).
        The silhouette term (``foreground_weight``) is off here: with it at 20 the clips went 0.306 / 0.238 /
        0.135 -> 0.282 / 0.229 / 0.160, and 59.0 / 80.2 / 96.6 % -> 59.0 / 83.7 / 92.6 % of the points within
        0.3 shoulder widths, level on the mean of the three (BENCHMARKS.md, "The silhouette term"). On the
        plain-clothes renderings, with ground truth, it is what this preset lacks against the default (7.57
        -> 5.28 px, the median lower on 45 of 52), but with the colour terms as shipped walk is worse with
        it at 8 of 10 seeds and settings (BENCHMARKS.md, "Why the default beats the flow preset").
        The sweep of the arms (``sweep_every``) runs here on the arms whose hands tell by their colour, with
        that colour in its score (``colour_weight``, ``sweep_needs_colour``): on those clips the elbow and
        wrist error went 0.298 / 0.238 / 0.134 -> 0.278 / 0.238 / 0.122 shoulder widths (book / sister /
        walk; 57.6 / 80.2 / 96.6 % -> 60.2 / 80.2 / 99.1 % of the points within 0.3), at 9.4 / 11.9 / 8.9
        fps against 11.9 / 12.0 / 10.8. Sister's first frame hides the hands, so none of its arms told by
        its colour and none was swept; with a generic skin colour for such hands (``colour_skin``) and the
        colour judging the restart after a sweep (``colour_judge``) the clips went to 0.278 / 0.110 / 0.134
        (60.2 / 93.6 / 98.6 %): sister's lost arm is found. The sweep without the colour searched limbs by
        their grey likeness to the first frame only, which folding clothes and turning hands spoil: walk
        went to 0.185 shoulder widths (81.8 % within 0.3). With the search from the elbow as well
        (``sweep_from_elbow``) book's hands, risen to the chin, are found: 0.278 / 0.110 / 0.134 -> 0.102 /
        0.162 / 0.125 (97.5 / 93.6 / 98.3 %), and with the judge's elbow tolerance widened to 3 % of the
        frame's width 0.102 / 0.089 / 0.136 (97.5 / 99.4 / 94.9 %): every clip within issue 4's bars on six
        seeds of the searches and four neighbouring settings (BENCHMARKS.md, "The colour judge's elbow
        tolerance at 3 %"). On grey video this preset is what it was before the colour.
        The light starts at none here, and its turn stays out of the normal equations (``first_light``,
        ``relight_jacobian``): with both the clips went 0.147 / 0.089 / 0.136 -> 0.191 / 0.110 / 0.148.
        """
        return cls(flow_init=True, reparam_from_deg=0.0, keyframe_weight=0.15, fine_iterations=0, gain_range=(0.5, 2.0),
                   recall=False, foreground_weight=0.0, colour_weight=1.0, sweep_needs_colour=True, colour_skin=True,
                   colour_judge=0.5, sweep_from_elbow=True, first_light=False, relight_jacobian=False)

    @classmethod
    def fast(cls) -> TrackerOptions:
        """Four Gauss-Newton iterations at full resolution instead of eight: less accurate, not always faster.

        On the bench's four renderings (90 frames, 320x240) the median error is higher on all four (1.21 /
        3.13 / 2.37 / 2.20 against 1.13 / 1.14 / 2.17 / 1.56 px, with the silhouette term), at 1.1-1.6
        times the default's fps in one run and 0.9-1.6 in three at aeb5ed6: a limb it loses costs restarts
        and searches (BENCHMARKS.md).
        """
        return cls(fine_iterations=0)

    @classmethod
    def paper(cls) -> TrackerOptions:
        """The paper's method: one linear least-squares solve per frame, full resolution, no weights."""
        return cls(levels=1, iterations=1, fine_iterations=0, robust=False, keyframe_weight=0.0, photometric=False,
                   template_gradient=True, prior_pixels=0.0, min_evidence=0.0, restarts=(), recall=False,
                   foreground_weight=0.0)


# the closed ranges of the plain numeric options (the others are checked where they are more than a range)
_BOUNDS: dict[str, tuple[float, float]] = {
    "levels": (0, np.inf), "iterations": (1, np.inf), "fine_iterations": (0, np.inf), "coarsest_width": (1, np.inf),
    "reparam_from_deg": (0.0, 90.0), "keyframe_weight": (0.0, np.inf),
    "max_points": (1, np.inf), "damping": (0.0, np.inf), "min_facing": (-1.0, 1.0), "tolerance_px": (0.0, np.inf),
    "margin": (0, np.inf), "prior_pixels": (0.0, np.inf), "min_evidence": (0.0, np.inf), "light_ridge": (0.0, np.inf),
    "min_first_light": (0.0, np.inf),
    "min_part_pixels": (0, np.inf), "lost_confidence": (-1.0, 1.0), "restart_drop": (-2.0, 2.0),
    "search_every": (1, np.inf), "search_min_seen": (0.0, 1.0), "sweep_every": (0, np.inf),
    "search_coverage": (0.0, np.inf), "restart_coverage": (0.0, 2.0), "blas_threads": (0, np.inf),
    "foreground_weight": (0.0, np.inf), "colour_weight": (0.0, np.inf), "colour_judge": (0.0, 2.0),
    "seed": (0, np.inf),
}
# the option sets `pintrack track --method` names, for the command line and the benchmark alike
PRESETS = {"pintrack": TrackerOptions, "fast": TrackerOptions.fast, "flow": TrackerOptions.flow,
           "paper": TrackerOptions.paper}
