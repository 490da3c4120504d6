"""Monte-Carlo campaigns: many in-process flights on Ray, one row each, and their statistics.

``python -m tailsitter_bringup.campaign FILE`` (``__main__``): the campaign file (``schema``)
names the axes, ``runset`` resolves their product into runs with stable ids, ``engine`` flies
them on a local Ray or a cluster, ``table`` writes runs.csv as they finish, ``summary`` and
``figures`` turn it into summary.md and PNGs; ``driver`` strings these together.
docs/campaigns.md is the user's guide.
"""
