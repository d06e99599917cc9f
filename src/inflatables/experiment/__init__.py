"""The paper's experiment: the protocol and its records (:mod:`.protocol`), what a curve's
sweeps share (:mod:`.setup`), the inflation and compression steps (:mod:`.steps`), their
schedule over processes (:mod:`.schedule`), one curve (:mod:`.curve`), many mesh
realisations of it (:mod:`.simulate`), the measures taken from a state
(:mod:`.analysis`) and the estimate of a run before it starts (:mod:`.estimates`).
"""
