name: "../../e 🙂"
steps: 5
