description: 'it''s quoted'
name: "a \" b"  # a "comment
steps: 5
