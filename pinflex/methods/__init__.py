"""How a problem is solved: Pontryagin's principle (:mod:`.pontryagin`), direct collocation
(:mod:`.direct`), the initial guesses both share (:mod:`.guesses`), and the strategy that
composes them (:mod:`.strategy`)."""
