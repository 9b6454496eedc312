"""The API: one problem (:func:`.solve.solve`), many (:func:`.batch.solve_batch`),
a trajectory (:func:`.track.track`) and a grid of inputs (:func:`.workmap.count_map`)."""
