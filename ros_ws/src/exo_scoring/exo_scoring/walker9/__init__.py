"""Scores of a walker9 run as Nataraj & van den Bogert (2017) define them (pure numpy; no ROS).

Source: ``shared/papers/nataraj_vandenbogert_2017_lqr_walking.md``, sections 2.3 and 2.5 and
Tables 2 and 3. State ``x = [q, qd]`` (18 entries) in the model's coordinates
(``exo_plant.models.walker9``): ``q = [hip_x, hip_y, trunk, hip_r, knee_r, ankle_r, hip_l,
knee_l, ankle_l]`` (m, m, rad absolute, rad relative) and their rates; torques ``u`` are the six
joint torques in ``q[3:]`` order, N m. ``x_o(t)``, ``u_o(t)`` are the optimal gait
(``exo_plant.references.walker9``); ``y = x - x_o`` and ``v = u - u_o`` are the state error and
the feedback torque (section 2.3.1, the paper's "surrogate variables"). ``n`` state samples
``t_0 .. t_{n-1}``; sample ``k`` starts control period ``k``.

One module per part, each importing only those before it, each stating its definitions:

* ``coordinates``: the state and torque names and indices, the optimal gait's protocol;
* ``falls``: the two times to fall (section 2.5's 20-sigma rule and the 0.75 m hip height);
* ``measures``: RMS over a run (the effort) and the state error ``y``;
* ``feedback``: the full-state gain ``K`` of a law, ``v = -K y`` and each state's contribution;
* ``tables``: Tables 2 and 3 and their text;
* ``series``: the aligned samples of a run, from a ``Trajectory`` or a ``RunData`` (bag);
* ``scores``: ``Walker9Scores``, ``score_series`` and ``score_walker9``.
"""
