"""placeholder"""
def bug1(scene, **kw):
    raise NotImplementedError
