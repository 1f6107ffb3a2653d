"""Models: the linearised Whipple bicycle, the rider (gains, neuromuscular lag, delay), the closed
loop, the pull-force map and the symbolic loop.
"""
