robots: []
