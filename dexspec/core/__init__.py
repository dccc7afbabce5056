"""What every backend and the runtime share: the task interface, the term registries, the action mapping and the
JSON-in-MCAP log format. numpy only: no MuJoCo, no torch, no serial bus."""
