"""The report (``softbot demo``): ``demo.run_demo`` writes index.html and a section per robot; each
section module draws what its study (``softbot.studies``) computes."""
