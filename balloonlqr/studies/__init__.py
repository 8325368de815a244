"""Studies built on the model, design and simulation rooms: claims, pointing, Monte Carlo."""
