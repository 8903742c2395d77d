"""Action-Related Places (not built yet).

Will hold the Generalized Success Model of the paper (SVMs per object pose, a Point Distribution
Model over their boundaries, regression from object pose to deformation modes) learned from
projection trials, and the on-line computation of ARPlaces from pose beliefs.
"""
