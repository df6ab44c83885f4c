"""What each command's stage returns: a typed result per command (:class:`marsecli.results.Result`),
its fields with their units, one module per stage family."""
