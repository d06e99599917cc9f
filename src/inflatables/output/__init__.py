"""What a run writes: its folder, checked, locked and published whole (:mod:`.folder`),
the result files (:mod:`.files`: tables, ParaView states), plots (:mod:`.plots`) and the
HTML report (:mod:`.report`)."""
