"""Build it and check it elsewhere: the particle as CAD (:mod:`.cad`: STEP, STL), its
printable moulds (:mod:`.moulds`), and the continuum case as input decks for CalculiX and
ABAQUS (:mod:`.decks`)."""
