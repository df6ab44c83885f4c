"""The 3-D view of a trial (MeshCat): the exoskeleton and its wearer moving as in the trial, the
reference and actual wrist paths, the swivel plane and the safety supervisor's colour cue, as
one self-contained HTML page (:mod:`marsecli.view.files`) or served on 127.0.0.1
(:mod:`marsecli.view.serve`)."""
