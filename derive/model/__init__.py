"""The symbolic model: G(4,1) (:mod:`.algebra`), the paper's construction
(:mod:`.construction`, Sec. 4), the octic (:mod:`.octic`, Eqs. 34-37) on the paper
base (:mod:`.paper_base`) and on any base (:mod:`.universal`)."""
