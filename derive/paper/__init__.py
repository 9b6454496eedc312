"""What the paper prints: its tables (:mod:`.tables`) and the appendix diff (:mod:`.appendix`)."""
