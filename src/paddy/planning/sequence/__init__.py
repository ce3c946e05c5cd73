"""Order of the inner tracks for C-type headland turns (dissertation section 4, eqs. 4.1-4.7).

The tracks are numbered across the field (track number k + 1 is index k here), all parallel.
Track k runs from its start end `start_xy[k]` to its end end `end_xy[k]` ("forward"). With
C turns the tractor leaves a track at the end it drove to and enters the next one from the
same side of the field, so the directions alternate with the position in the order: the
turn after position p is made at the end ends if position p is driven forward, else at the
start ends. An order is therefore the track sequence plus the direction of its first track.

The cost of an order (eq. 4.6) is the sum over its turns of the turn distance (eq. 4.1)
times the infeasibility factor (eq. 4.5), plus the entrance-weighted distances to its
first entry point and from its last exit point. For puddling (eqs. 4.2-4.4) the order visits
the odd-numbered tracks first, then the even-numbered ones; the turn from the last odd track
to the first even one (eq. 4.4) is an ordinary turn of the sequence. Tillage with the C
pattern uses a single block of all tracks.

Eq. 4.1 is printed with tan; we use the cot correction of SPEC: a swath of half-width 0.5 w
meeting the inner border at the acute angle phi must run 0.5 w cot(phi) past it (0 when
perpendicular), at the exit and at the re-entry end.

Orders (`Gathering`, `OneWay`, `GeneticOrder`, `ExactOrder`) share one protocol,
`TrackOrderer.order(problem) -> TrackOrder`. Only the optimising orders (GA, exact) promise
to avoid infeasible (closer than 2R) transitions whenever a feasible order exists; the two
fixed patterns report theirs in `TrackOrder.infeasible_transitions`.

Modules: `ends` (the tracks as the order sees them), `costs` (eqs. 4.1, 4.5, 4.6),
`problem` (`SequenceProblem`, `TrackOrder`, the `TrackOrderer` protocol), `patterns`
(gathering, one way), `local_search`, `genetic` (the GA), `exact` (Held-Karp), `built_turns`
(costs from the route's own turns) and `orderers` (by name, `solve`).
"""
