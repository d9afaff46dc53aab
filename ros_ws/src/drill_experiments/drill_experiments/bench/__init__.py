"""`make bench`: drill_sim against SciPy (`bench`, `scipy_model`) and the live graph at 1 kHz
(`graph_bench`)."""
