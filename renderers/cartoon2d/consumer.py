"""placeholder"""
def load_face(*a, **k): raise NotImplementedError
class CartoonRenderer: pass
